// direct: Gaussian elimination. Dense F: Eigen's partial-pivoting LU of (I − diag(ρ_c) F) per
// channel, O(n³). Sparse F: Eigen's SparseLU. One "iteration"; the residual is that of the
// computed B (rounding only).
#include "core/error.h"
#include "radiosity/radiosity.h"

#include <cmath>

#include <Eigen/LU>
#include <Eigen/SparseLU>


namespace lambert::radiosity {

Solution solve_direct(const System &s, const Options &) {
    const auto n = static_cast<Eigen::Index>(s.size());
    Solution out;
    out.B.resize(n, 3);
    for (int c = 0; c < 3; ++c) {
        if (s.F->storage() == formfactor::Storage::dense) {
            const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n) - s.rho.col(c).asDiagonal() * s.F->dense_F_;
            out.B.col(c) = A.partialPivLu().solve(s.E.col(c));
        } else {
            Eigen::SparseMatrix<double> I(n, n);
            I.setIdentity();
            const Eigen::SparseMatrix<double> A = I - Eigen::SparseMatrix<double>(s.rho.col(c).asDiagonal() * s.F->sparse_F_);
            Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
            lu.compute(A);
            if (lu.info() != Eigen::Success) throw std::runtime_error("sparse LU failed: " + lu.lastErrorMessage());
            out.B.col(c) = lu.solve(s.E.col(c));
        }
    }
    out.iterations = 1;
    out.residuals.push_back(relative_residual(s, out.B));
    out.converged = std::isfinite(out.residuals.back());
    return out;
}

}  // namespace lambert::radiosity
