// southwell: progressive refinement by shooting (Cohen, Chen, Wallace & Greenberg, "A
// Progressive Refinement Approach to Fast Radiosity Image Generation", SIGGRAPH 1988).
// Unshot radiosity ΔB starts at E. Each shot takes the patch i with the most unshot power
// A_i Σ_c ΔB_ic and distributes it: for every j, ΔB_j and B_j grow by ρ_j F_ji ΔB_i; then
// ΔB_i = 0. F_ji is read from column i of F (a transposed copy), not from A_i F_ij / A_j: the
// two differ when F is not exactly reciprocal, and only the former solves the same system as
// the other solvers.
// Stops when the relative residual < tol (checked every ⌈n/10⌉ shots), after max_shots shots,
// or when the unshot power falls to unshot_fraction of the emitted power. with_ambient() gives
// a displayable intermediate solution.
#include "core/interrupt.h"
#include "radiosity/radiosity.h"


namespace lambert::radiosity {

Solution solve_southwell(const System &s, const Options &o) {
    Solution out;
    const auto n = static_cast<Eigen::Index>(s.size());
    out.B = s.E;
    Radiosity unshot = s.E;
    Eigen::VectorXd power = s.area.cwiseProduct(unshot.rowwise().sum());
    const double emitted = power.sum();
    const long long shot_limit = o.max_shots > 0 ? o.max_shots : static_cast<long long>(o.max_iterations) * std::max<Eigen::Index>(n, 1);
    const Eigen::Index check_every = std::max<Eigen::Index>(1, n / 10);
    // Columns of F as rows: Ft(i, j) = F_ji.
    const Eigen::SparseMatrix<double, Eigen::RowMajor> Ft =
        s.F->storage() == formfactor::Storage::dense ? Eigen::SparseMatrix<double, Eigen::RowMajor>(s.F->dense_F_.transpose().sparseView())
                                                     : Eigen::SparseMatrix<double, Eigen::RowMajor>(s.F->sparse_F_.transpose());
    long long shots = 0;
    while (shots < shot_limit) {
        if (shots % 1024 == 0) check_interrupt();
        Eigen::Index i;
        const double p = power.maxCoeff(&i);
        if (p <= 0 || (o.unshot_fraction > 0 && power.sum() <= o.unshot_fraction * emitted)) break;
        const Eigen::RowVector3d dB = unshot.row(i);
        unshot.row(i).setZero();
        power(i) = 0;
        for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(Ft, i); it; ++it) {
            const Eigen::Index j = it.col();
            const Eigen::RowVector3d received = s.rho.row(j).cwiseProduct(dB) * it.value();  // ρ_j F_ji ΔB_i
            out.B.row(j) += received;
            unshot.row(j) += received;
            power(j) = s.area(j) * unshot.row(j).sum();
        }
        ++shots;
        if (shots % check_every == 0) {
            out.residuals.push_back(relative_residual(s, out.B));
            if (out.residuals.back() < o.tol) {
                out.converged = true;
                break;
            }
        }
    }
    out.iterations = static_cast<int>(shots);
    if (!out.converged) {
        out.residuals.push_back(relative_residual(s, out.B));
        out.converged = out.residuals.back() < o.tol;
    }
    return out;
}

}  // namespace lambert::radiosity
