// gauss-seidel: gathering sweeps that use each new B_i at once,
//   B_i ← E_i + ρ_i Σ_j F_ij B_j   for i = 0 … n−1 in order,
// from B = E. Converges under the same conditions as Jacobi, typically about twice as fast.
// The history holds each sweep's relative change ‖ΔB‖/‖E‖, which costs nothing; when it falls
// below tol the true residual is computed (one more pass over F), recorded, and must be below
// tol to stop. Otherwise stops after max_iterations sweeps.
#include "core/interrupt.h"
#include "radiosity/radiosity.h"


namespace lambert::radiosity {

Solution solve_gauss_seidel(const System &s, const Options &o) {
    Solution out;
    out.B = s.E;
    const auto n = static_cast<Eigen::Index>(s.size());
    const double norm_E = s.E.norm() > 0 ? s.E.norm() : 1.0;
    for (int k = 0; k < o.max_iterations; ++k) {
        check_interrupt();
        double change2 = 0;
        for (Eigen::Index i = 0; i < n; ++i) {
            const Eigen::RowVector3d updated = s.E.row(i) + s.rho.row(i).cwiseProduct(gather_row(*s.F, i, out.B));
            change2 += (updated - out.B.row(i)).squaredNorm();
            out.B.row(i) = updated;
        }
        if (sweep_converged(s, o, out, k, std::sqrt(change2) / norm_E)) break;
    }
    finish_sweeps(s, out);
    return out;
}

// block-gauss-seidel: Gauss–Seidel over the rows this process holds, Jacobi between processes
// (System::exchange): each sweep updates this process's rows in order, using their new values
// at once and the other processes' values of the sweep before, then shares them. On one process
// it is gauss-seidel, B for B; on K it converges about as fast (for a handful of blocks), but
// its iterates depend on how the rows were dealt, so it agrees with the others within the
// tolerance, not bit for bit. Every process computes the change on the whole iterate it then
// holds, so they stop together.
Solution solve_block_gauss_seidel(const System &s, const Options &o) {
    Solution out;
    out.B = s.E;
    const auto n = static_cast<Eigen::Index>(s.size());
    const double norm_E = s.E.norm() > 0 ? s.E.norm() : 1.0;
    for (int k = 0; k < o.max_iterations; ++k) {
        check_interrupt();
        const Radiosity before = out.B;
        for (Eigen::Index i = 0; i < n; ++i)
            if (s.F->holds(static_cast<std::size_t>(i)))
                out.B.row(i) = s.E.row(i) + s.rho.row(i).cwiseProduct(gather_row(*s.F, i, out.B));
        if (s.exchange) s.exchange->share(out.B);
        if (sweep_converged(s, o, out, k, (out.B - before).norm() / norm_E)) break;
    }
    finish_sweeps(s, out);
    return out;
}

}  // namespace lambert::radiosity
