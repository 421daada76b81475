// jacobi: gathering iteration B⁽ᵏ⁺¹⁾ = E + ρ∘(F B⁽ᵏ⁾) from B⁽⁰⁾ = E. Converges for ρ < 1 and row
// sums ≤ 1 (the iteration matrix diag(ρ) F has norm ≤ max ρ < 1 in the ∞-norm), linearly
// with rate ≤ max ρ. Stops at relative residual < tol or max_iterations sweeps.
// Runs on rows distributed over processes too (System::exchange): each sweep computes this
// process's rows of F B and shares them; every process then holds the whole iterate and computes
// the same residual, so all stop together, with the same bits as one process.
#include "core/interrupt.h"
#include "radiosity/radiosity.h"


namespace lambert::radiosity {

Solution solve_jacobi(const System &s, const Options &o) {
    Solution out;
    out.B = s.E;
    const double norm_E = s.E.norm() > 0 ? s.E.norm() : 1.0;
    for (int k = 0; k < o.max_iterations; ++k) {
        check_interrupt();
        const Radiosity gathered = s.E + s.rho.cwiseProduct(apply_F(s, out.B));
        // The residual of the previous iterate is the step just taken.
        const double change = (gathered - out.B).norm() / norm_E;
        out.B = gathered;
        if (sweep_converged(s, o, out, k, change)) break;
    }
    finish_sweeps(s, out);
    return out;
}

}  // namespace lambert::radiosity
