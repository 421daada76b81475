// The radiosity system and what every solver shares: F B, the residual, the energy balance.
#include "core/check.h"
#include "core/error.h"
#include "radiosity/radiosity.h"

#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace lambert::radiosity {

System make_system(const PatchMesh &mesh, const formfactor::FormFactors &F) {
    System s;
    s.F = &F;
    const auto n = static_cast<Eigen::Index>(F.size());
    s.rho.resize(n, 3);
    s.E.resize(n, 3);
    s.area.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        const Patch &p = mesh.patches[i];
        const Material &m = mesh.surfaces[p.surface].material;
        for (int c = 0; c < 3; ++c) s.rho(i, c) = m.rho[c], s.E(i, c) = m.E[c];
        s.area(i) = p.area;
    }
    return s;
}

namespace {
// Σ_j f_j b_c[j] for c = 0, 1, 2: a SIMD reduction (OpenMP simd, no runtime), compiled twice,
// for the baseline x86-64 and for AVX2 + FMA, picked once per process by what the CPU has.
// Each compiles to a fixed summation order: results depend only on the inputs and the CPU.
#define LAMBERT_DOT3_BODY                                                    \
    double s0 = 0, s1 = 0, s2 = 0;                                           \
    _Pragma("omp simd reduction(+ : s0, s1, s2)") for (long j = 0; j < n; ++j) { \
        s0 += f[j] * b0[j];                                                  \
        s1 += f[j] * b1[j];                                                  \
        s2 += f[j] * b2[j];                                                  \
    }                                                                        \
    return {s0, s1, s2};
Eigen::RowVector3d dot3_baseline(const double *f, const double *b0, const double *b1, const double *b2, long n) { LAMBERT_DOT3_BODY }
#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) Eigen::RowVector3d dot3_avx2(const double *f, const double *b0, const double *b1,
                                                                   const double *b2, long n) {
    LAMBERT_DOT3_BODY
}
#endif
#undef LAMBERT_DOT3_BODY
using Dot3 = Eigen::RowVector3d (*)(const double *, const double *, const double *, const double *, long);
Dot3 pick_dot3() {
#if defined(__x86_64__)
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return dot3_avx2;
#endif
    return dot3_baseline;
}
const Dot3 dot3 = pick_dot3();
}  // namespace

Eigen::RowVector3d gather_row(const formfactor::FormFactors &F, Eigen::Index i, const Radiosity &B) {
    // Σ_j F_ij B_j: one pass over row i of F (contiguous, row-major); memory-bound for dense F.
    if (F.storage() == formfactor::Storage::dense) {
        const auto n = F.dense_F_.cols();
        return dot3(F.dense_F_.data() + F.dense_row(static_cast<std::size_t>(i)) * n, B.col(0).data(), B.col(1).data(), B.col(2).data(),
                    static_cast<long>(n));
    }
    Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(F.sparse_F_, i); it; ++it) sum += it.value() * B.row(it.col());
    return sum;
}

namespace {
/// Row i of M (rows in parallel) for the rows F holds, 0 for the others.
template <class RowFn>
Radiosity held_rows(const formfactor::FormFactors &F, Eigen::Index rows, RowFn &&row) {
    // Each row is computed alone, so the result does not depend on threads.
    Radiosity out = Radiosity::Zero(rows, 3);
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, rows, 64), [&](const auto &range) {
        for (Eigen::Index i = range.begin(); i < range.end(); ++i)
            if (F.holds(static_cast<std::size_t>(i))) out.row(i) = row(i);
    });
    return out;
}
}  // namespace

Radiosity apply_F(const formfactor::FormFactors &F, const Radiosity &B) {
    LAMBERT_CHECK(F.holds_every_row());
    return held_rows(F, B.rows(), [&](Eigen::Index i) { return gather_row(F, i, B); });
}

Radiosity apply_F(const System &s, const Radiosity &B) {
    if (!s.exchange) return apply_F(*s.F, B);
    Radiosity out = held_rows(*s.F, B.rows(), [&](Eigen::Index i) { return gather_row(*s.F, i, B); });
    s.exchange->share(out);
    return out;
}

double relative_residual(const System &s, const Radiosity &B) {
    const double norm_E = s.E.norm();
    const Radiosity r = s.E + s.rho.cwiseProduct(apply_F(s, B)) - B;
    const double residual = norm_E > 0 ? r.norm() / norm_E : r.norm();
    return finite_or_infinite(residual);
}

bool sweep_converged(const System &s, const Options &o, Solution &out, int sweep, double change) {
    out.iterations = sweep + 1;
    out.residuals.push_back(finite_or_infinite(change));
    if (!(out.residuals.back() < o.tol)) return false;
    out.residuals.back() = relative_residual(s, out.B);
    out.converged = out.residuals.back() < o.tol;
    return out.converged;
}

void finish_sweeps(const System &s, Solution &out) {
    if (!out.converged && !out.residuals.empty()) out.residuals.back() = relative_residual(s, out.B);
}

double relative_rms_difference(const PatchMesh &mesh, const Radiosity &a, const Radiosity &b) {
    double num = 0, den = 0;
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
        const double A = mesh.patches[static_cast<std::size_t>(i)].area;
        num += A * (a.row(i) - b.row(i)).squaredNorm();
        den += A * b.row(i).squaredNorm();
    }
    return den > 0 ? std::sqrt(num / den) : 0.0;
}

Radiosity with_ambient(const System &s, const Radiosity &B, const Radiosity &unshot) {
    const double total_area = s.area.sum();
    const Eigen::RowVector3d mean_unshot = (s.area.transpose() * unshot) / total_area;
    const Eigen::RowVector3d mean_rho = (s.area.transpose() * s.rho) / total_area;
    const Eigen::RowVector3d ambient = mean_unshot.cwiseQuotient((Eigen::RowVector3d::Ones() - mean_rho));
    return B + s.rho.cwiseProduct(Radiosity::Ones(B.rows(), 3) * ambient.asDiagonal());
}

EnergyBalance energy_balance(const System &s, const Radiosity &B, double square_meters_per_unit2) {
    const Radiosity H = apply_F(s, B);  // irradiance by the row form (reciprocity)
    // Each row's sum (in column 0), where F's rows are distributed shared like F B.
    Radiosity sums = held_rows(*s.F, static_cast<Eigen::Index>(s.size()), [&](Eigen::Index i) {
        double sum = 0;
        s.F->for_each_in_row(static_cast<std::size_t>(i), [&](std::size_t, double Fij, double) { sum += Fij; });
        return Eigen::RowVector3d(sum, 0, 0);
    });
    if (s.exchange) s.exchange->share(sums);
    const Eigen::VectorXd row_sums = sums.col(0);
    EnergyBalance e;
    for (int c = 0; c < 3; ++c) {
        e.emitted[c] = square_meters_per_unit2 * s.area.dot(s.E.col(c));
        e.absorbed[c] = square_meters_per_unit2 * s.area.dot((Eigen::VectorXd::Ones(s.area.size()) - s.rho.col(c)).cwiseProduct(H.col(c)));
        e.escaped[c] = square_meters_per_unit2 * s.area.dot(B.col(c).cwiseProduct(Eigen::VectorXd::Ones(s.area.size()) - row_sums));
    }
    return e;
}

}  // namespace lambert::radiosity
