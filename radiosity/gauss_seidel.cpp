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
        out.iterations = k + 1;
        out.residuals.push_back(finite_or_infinite(std::sqrt(change2) / norm_E));
        if (out.residuals.back() < o.tol) {
            out.residuals.back() = relative_residual(s, out.B);
            if (out.residuals.back() < o.tol) {
                out.converged = true;
                break;
            }
        }
    }
    if (!out.converged && !out.residuals.empty()) out.residuals.back() = relative_residual(s, out.B);
    return out;
}

}  // namespace lambert::radiosity
