// Radiosity solvers against closed forms: the furnace, two- and three-surface enclosures with
// closed-form F (solved by Cramer's rule), the energy balance, and agreement with `direct`
// within the bound the tolerance implies.
#include "core/fp_traps.h"
#include "core/ray_scene.h"
#include "formfactor/analytic.h"
#include "formfactor/formfactor.h"
#include "radiosity/furnace.h"
#include "radiosity/radiosity.h"

#include <catch2/catch.hpp>

#include <barrier>
#include <limits>
#include <thread>

using namespace lambert;

namespace {

formfactor::FormFactors dense(const Eigen::MatrixXd &M) {
    formfactor::FormFactors F;
    F.n_ = static_cast<std::size_t>(M.rows());
    F.dense_F_ = M;
    F.dense_E_ = Eigen::MatrixXd::Zero(M.rows(), M.cols());
    return F;
}

radiosity::System system(const formfactor::FormFactors &F, const Eigen::MatrixXd &rho, const Eigen::MatrixXd &E, const Eigen::VectorXd &A) {
    radiosity::System s;
    s.F = &F;
    s.rho = rho;
    s.E = E;
    s.area = A;
    return s;
}

/// x = M⁻¹ b by Cramer's rule (closed form for the small systems below).
Eigen::VectorXd cramer(const Eigen::MatrixXd &M, const Eigen::VectorXd &b) {
    auto det = [](const Eigen::MatrixXd &m) {
        if (m.rows() == 2) return m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
        return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
               m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    };
    Eigen::VectorXd x(b.size());
    for (Eigen::Index k = 0; k < b.size(); ++k) {
        Eigen::MatrixXd Mk = M;
        Mk.col(k) = b;
        x(k) = det(Mk) / det(M);
    }
    return x;
}

void check_closed_form(const Eigen::MatrixXd &Fm, const Eigen::VectorXd &A, const Eigen::MatrixXd &rho, const Eigen::MatrixXd &E) {
    const formfactor::FormFactors F = dense(Fm);
    const radiosity::System s = system(F, rho, E, A);
    for (const radiosity::SolverInfo &solver : radiosity::solvers()) {
        INFO(solver.name);
        radiosity::Options o;
        o.solver = solver.name;
        o.tol = 1e-10;
        const radiosity::Solution sol = radiosity::solve(s, o);
        REQUIRE(sol.converged);
        for (int c = 0; c < 3; ++c) {
            const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(Fm.rows(), Fm.rows()) - rho.col(c).asDiagonal() * Fm;
            const Eigen::VectorXd exact = cramer(M, E.col(c));
            for (Eigen::Index i = 0; i < exact.size(); ++i) REQUIRE(sol.B(i, c) == Approx(exact(i)).epsilon(1e-8));
        }
    }
}

}  // namespace

TEST_CASE("radiosity: two-surface enclosure (a body inside an enclosure) matches the closed form", "[radiosity]") {
    // A convex body of area 1 inside an enclosure of area 4: F_12 = 1, F_21 = A_1/A_2, F_22 = 1 − A_1/A_2.
    Eigen::MatrixXd F(2, 2);
    F << 0, 1, 0.25, 0.75;
    Eigen::MatrixXd rho(2, 3), E(2, 3);
    rho << 0.3, 0.5, 0.1, 0.6, 0.2, 0.9;
    E << 1, 2, 0, 0.2, 0, 0.5;
    check_closed_form(F, Eigen::Vector2d(1, 4), rho, E);
}

TEST_CASE("radiosity: three-surface enclosure (floor, ceiling, walls of a cube) matches the closed form", "[radiosity]") {
    const double a = analytic::parallel_rectangles(1, 1, 1), w = 1 - a;  // floor→ceiling, floor→walls
    Eigen::MatrixXd F(3, 3);
    F << 0, a, w,  //
        a, 0, w,   //
        w / 4, w / 4, 1 - w / 2;  // reciprocity: A_w = 4 A_f
    Eigen::MatrixXd rho(3, 3), E(3, 3);
    rho << 0.7, 0.7, 0.7, 0.2, 0.4, 0.6, 0.5, 0.5, 0.1;
    E << 0, 0, 0, 10, 8, 6, 0, 0.5, 0;
    check_closed_form(F, Eigen::Vector3d(1, 1, 4), rho, E);
}

TEST_CASE("radiosity: a residual that is not finite reads infinite, and no solver calls it converged", "[radiosity]") {
    // E whose squares overflow (the loaders refuse such scenes; the library must not report
    // them as solved): the residual's norm is not finite, so it is ∞, never NaN or 0.
    // The overflow is the point here: the debug builds' floating-point traps are off for it.
    const FpTrapsOff no_traps;
    const test::Furnace furnace(64);
    radiosity::System s = radiosity::make_system(furnace.mesh, furnace.F);
    s.E.setConstant(1e300);
    const radiosity::Radiosity B = s.E;
    REQUIRE(radiosity::relative_residual(s, B) == std::numeric_limits<double>::infinity());
    for (const char *solver : {"direct", "jacobi", "gauss-seidel"}) {
        INFO(solver);
        radiosity::Options o;
        o.solver = solver;
        o.max_iterations = 20;
        const radiosity::Solution sol = radiosity::solve(s, o);
        REQUIRE_FALSE(sol.converged);
        REQUIRE_FALSE(sol.residuals.empty());
        REQUIRE(sol.residuals.back() == std::numeric_limits<double>::infinity());
    }
}

TEST_CASE("radiosity: furnace box gives B = E/(1-rho) on every patch for every solver, energy balances", "[radiosity]") {
    const test::Furnace furnace(1024);
    const radiosity::System s = radiosity::make_system(furnace.mesh, furnace.F);
    // |B − B*|_∞ ≤ tol ‖E‖ / (1 − ρ) (see the next test): tol = 1e-8 with ‖E‖ = √(3·54) and
    // ρ = 0.5 bounds the error by 2.5e-7, inside the 1e-6 asked for.
    for (const radiosity::SolverInfo &solver : radiosity::solvers()) {
        INFO(solver.name);
        radiosity::Options o;
        o.solver = solver.name;
        o.tol = 1e-8;
        const radiosity::Solution sol = radiosity::solve(s, o);
        REQUIRE(sol.converged);
        REQUIRE(!sol.residuals.empty());
        REQUIRE(sol.residuals.back() < 1e-8);
        for (Eigen::Index i = 0; i < sol.B.rows(); ++i)
            for (int c = 0; c < 3; ++c) REQUIRE(std::abs(sol.B(i, c) - 2.0) < 1e-6 * 2.0);
        const radiosity::EnergyBalance e = radiosity::energy_balance(s, sol.B, 1.0);
        for (int c = 0; c < 3; ++c) {
            REQUIRE(e.emitted[c] == Approx(6.0));  // 6 m² × 1 W/m²
            REQUIRE(std::abs(e.escaped[c]) < 1e-9 * e.emitted[c]);
            if (std::string(solver.name) == "direct") REQUIRE(std::abs(e.absorbed[c] + e.escaped[c] - e.emitted[c]) < 1e-9 * e.emitted[c]);
        }
    }
}

TEST_CASE("radiosity: every solver agrees with direct within what the tolerance implies, on every built-in scene", "[radiosity]") {
    for (const std::string &name : builtin_scene_names()) {
        const Scene scene = load_scene(name);
        if (!scene.has_emitter()) continue;
        INFO(name);
        double extent = 0;
        for (const Surface &s : scene.surfaces)
            for (const Polygon &p : s.faces)
                for (const Point3 &q : p.outer) extent = std::max(extent, glm::length(q));
        const PatchMesh mesh = mesh_scene(scene, {.max_edge = 0.3 * extent});
        const auto quads = mesh.index_quads();
        const RayScene rays(mesh.vertices, quads);
        formfactor::Options fo;
        fo.samples = 4;
        fo.progress = false;
        const formfactor::FormFactors F = formfactor::compute(mesh, rays, fo);
        const radiosity::System s = radiosity::make_system(mesh, F);
        radiosity::Options o;
        const radiosity::Solution reference = radiosity::solve(s, o);
        // |B − B*|_∞ ≤ ‖r‖_∞ / (1 − q) with q = max_i ρ_i Σ_j F_ij < 1, and ‖r‖_∞ ≤ tol ‖E‖.
        double q = 0;
        for (std::size_t i = 0; i < s.size(); ++i) {
            double row = 0;
            F.for_each_in_row(i, [&](std::size_t, double Fij, double) { row += Fij; });
            q = std::max(q, s.rho.row(static_cast<Eigen::Index>(i)).maxCoeff() * row);
        }
        REQUIRE(q < 1);
        for (const radiosity::SolverInfo &solver : radiosity::solvers()) {
            INFO(solver.name);
            o.solver = solver.name;
            const radiosity::Solution sol = radiosity::solve(s, o);
            REQUIRE(sol.converged);
            REQUIRE((sol.B - reference.B).cwiseAbs().maxCoeff() <= o.tol * s.E.norm() / (1 - q) + 1e-12 * reference.B.norm());
        }
    }
}

TEST_CASE("radiosity: southwell's ambient term makes early stops usable", "[radiosity]") {
    Eigen::MatrixXd Fm(3, 3);
    const double a = analytic::parallel_rectangles(1, 1, 1), w = 1 - a;
    Fm << 0, a, w, a, 0, w, w / 4, w / 4, 1 - w / 2;
    const formfactor::FormFactors F = dense(Fm);
    Eigen::MatrixXd rho = Eigen::MatrixXd::Constant(3, 3, 0.6), E = Eigen::MatrixXd::Zero(3, 3);
    E.row(1).setConstant(5);
    const radiosity::System s = system(F, rho, E, Eigen::Vector3d(1, 1, 4));
    radiosity::Options o;
    o.solver = "southwell";
    o.max_shots = 3;
    const radiosity::Solution early = radiosity::solve(s, o);
    REQUIRE(early.iterations == 3);
    o.solver = "direct";
    const radiosity::Solution exact = radiosity::solve(s, o);
    // Replay the three shots to get the unshot radiosity, then compare the errors.
    radiosity::Radiosity B = E, unshot = E;
    for (int shot = 0; shot < 3; ++shot) {
        Eigen::Index i;
        (s.area.asDiagonal() * unshot.rowwise().sum()).maxCoeff(&i);
        const Eigen::RowVector3d dB = unshot.row(i);
        unshot.row(i).setZero();
        for (Eigen::Index j = 0; j < 3; ++j) {
            const Eigen::RowVector3d r = rho.row(j).cwiseProduct(dB) * Fm(j, i);
            B.row(j) += r;
            unshot.row(j) += r;
        }
    }
    REQUIRE((B - early.B).cwiseAbs().maxCoeff() < 1e-12);
    const radiosity::Radiosity ambient = radiosity::with_ambient(s, early.B, unshot);
    REQUIRE((ambient - exact.B).norm() < (early.B - exact.B).norm());
}

namespace {
/// One of several processes of a distributed solve, run as threads: keeps the rows `owner`
/// gives it (formfactor::RowDistribution) and shares its rows of each iterate through a common
/// pool at a barrier (radiosity::Exchange), as MPI ranks do with MPI_Allgatherv.
struct ThreadProcess final : formfactor::RowDistribution, radiosity::Exchange {
    const std::vector<std::uint32_t> *owner = nullptr;
    std::uint32_t me = 0;
    radiosity::Radiosity *pool = nullptr;
    std::barrier<> *barrier = nullptr;
    bool mine(std::size_t i) const override { return (*owner)[i] == me; }
    bool keeps_rows() const override { return true; }
    bool gather(std::vector<std::vector<formfactor::RowEntry>> &, std::vector<std::uint8_t> &, const std::string &) const override {
        throw std::logic_error("the rows are kept");
    }
    void agree(const std::string &failure) const override { REQUIRE(failure.empty()); }
    std::vector<Routed> route(std::vector<Routed>) const override { throw std::logic_error("not routed here"); }
    void share_rows(std::span<double>) const override { throw std::logic_error("not shared here"); }
    double largest(double) const override { throw std::logic_error("not shared here"); }
    void begin_progress(const std::string &, std::uint64_t, bool) const override {}
    void advance_progress(std::uint64_t) const override {}
    void end_progress() const override {}
    void share(radiosity::Radiosity &M) const override {
        for (Eigen::Index i = 0; i < M.rows(); ++i)
            if (mine(static_cast<std::size_t>(i))) pool->row(i) = M.row(i);
        barrier->arrive_and_wait();
        for (Eigen::Index i = 0; i < M.rows(); ++i)
            if (!mine(static_cast<std::size_t>(i))) M.row(i) = pool->row(i);
        barrier->arrive_and_wait();  // nobody writes the pool again before everyone has read it
    }
};
}  // namespace

TEST_CASE("radiosity: jacobi on rows kept by several processes gives one process's solution, bit for bit", "[radiosity]") {
    const PatchMesh mesh = mesh_scene(load_scene("cornell"), {.max_edge = 150});
    const RayScene rays(mesh.vertices, mesh.index_quads());
    for (const formfactor::Storage storage : {formfactor::Storage::dense, formfactor::Storage::sparse}) {
        formfactor::Options o;
        o.samples = 4;
        o.progress = false;
        o.storage = storage;
        const formfactor::FormFactors whole = formfactor::compute(mesh, rays, o);
        radiosity::Options ro;
        ro.solver = "jacobi";
        ro.tol = 1e-9;
        const radiosity::System one = radiosity::make_system(mesh, whole);
        const radiosity::Solution expected = radiosity::solve(one, ro);
        const radiosity::EnergyBalance expected_balance = radiosity::energy_balance(one, expected.B, 1.0);
        REQUIRE(expected.converged);
        // A solver that needs the whole matrix refuses rows held by several processes.
        radiosity::System refused = one;
        ThreadProcess dummy;
        refused.exchange = &dummy;
        ro.solver = "gauss-seidel";
        CHECK_THROWS_WITH(radiosity::solve(refused, ro), Catch::Contains("needs the whole matrix"));
        ro.solver = "jacobi";

        const std::uint32_t processes = 3;
        const std::vector<std::uint32_t> owner = formfactor::deal_rows(formfactor::row_costs(mesh, o.method), processes);
        std::vector<ThreadProcess> process(processes);
        std::vector<formfactor::FormFactors> rows(processes);
        radiosity::Radiosity pool = radiosity::Radiosity::Zero(mesh.radiating_patches, 3);
        std::barrier<> barrier(processes);
        for (std::uint32_t p = 0; p < processes; ++p) {
            process[p].owner = &owner, process[p].me = p, process[p].pool = &pool, process[p].barrier = &barrier;
            formfactor::Options po = o;
            po.distribution = &process[p];
            rows[p] = formfactor::compute(mesh, rays, po);
            // It holds its own rows, as computed alone, and nothing else.
            std::size_t held = 0;
            for (std::size_t i = 0; i < mesh.radiating_patches; ++i) {
                REQUIRE(rows[p].holds(i) == process[p].mine(i));
                if (!rows[p].holds(i)) continue;
                ++held;
                std::vector<double> a, b;
                rows[p].for_each_in_row(i, [&](std::size_t j, double f, double e) { a.insert(a.end(), {double(j), f, e}); });
                whole.for_each_in_row(i, [&](std::size_t j, double f, double e) { b.insert(b.end(), {double(j), f, e}); });
                REQUIRE(a == b);
            }
            CHECK(held < mesh.radiating_patches);
            if (storage == formfactor::Storage::dense) CHECK(rows[p].dense_F_.rows() == static_cast<Eigen::Index>(held));
        }
        // A solve on the processes' rows, every process in its own thread at once.
        std::vector<radiosity::EnergyBalance> balance(processes);
        auto solve_on_processes = [&](const radiosity::Options &options) {
            std::vector<radiosity::Solution> solutions(processes);
            std::vector<std::jthread> threads;
            for (std::uint32_t p = 0; p < processes; ++p)
                threads.emplace_back([&, p] {
                    radiosity::System s = radiosity::make_system(mesh, rows[p]);
                    s.exchange = &process[p];
                    solutions[p] = radiosity::solve(s, options);
                    balance[p] = radiosity::energy_balance(s, solutions[p].B, 1.0);
                });
            threads.clear();  // joins them
            return solutions;
        };
        const std::vector<radiosity::Solution> solved = solve_on_processes(ro);
        const std::vector<radiosity::EnergyBalance> jacobi_balance = balance;
        // block-gauss-seidel: gauss-seidel on one process, B for B; on three, its own iterates,
        // which agree with the direct solve within what the tolerance implies (as gauss-seidel's).
        radiosity::Options bo = ro;
        bo.solver = "block-gauss-seidel";
        const radiosity::Solution block_one = radiosity::solve(one, bo);
        bo.solver = "gauss-seidel";
        CHECK(block_one.B == radiosity::solve(one, bo).B);
        bo.solver = "block-gauss-seidel";
        const std::vector<radiosity::Solution> blocks = solve_on_processes(bo);
        ro.solver = "direct";
        const radiosity::Solution exact = radiosity::solve(one, ro);
        // B − B* = −(I − ρF)⁻¹ r, and ‖(I − ρF)⁻¹‖_∞ ≤ 1 / (1 − ρ_max · max row sum): per channel
        // ‖B − B*‖₂ ≤ √n ‖r‖₂ / (1 − ρ_max · max row sum), with ‖r‖ < tol ‖E‖ at the stop.
        double row_max = 0;
        for (std::size_t i = 0; i < whole.size(); ++i) {
            double sum = 0;
            whole.for_each_in_row(i, [&](std::size_t, double f, double) { sum += f; });
            row_max = std::max(row_max, sum);
        }
        const double contraction = radiosity::max_reflectance(mesh) * row_max;
        REQUIRE(contraction < 1);
        for (std::uint32_t p = 0; p < processes; ++p) {
            REQUIRE(blocks[p].converged);
            CHECK(blocks[p].B == blocks[0].B);  // the processes stop together, on one iterate
            CHECK((blocks[p].B - exact.B).norm() <= std::sqrt(double(mesh.radiating_patches)) * bo.tol * one.E.norm() / (1 - contraction));
        }
        for (std::uint32_t p = 0; p < processes; ++p) {
            INFO("storage " << (storage == formfactor::Storage::dense ? "dense" : "sparse") << ", process " << p);
            CHECK(solved[p].B == expected.B);
            CHECK(solved[p].residuals == expected.residuals);
            CHECK(solved[p].iterations == expected.iterations);
            for (int c = 0; c < 3; ++c) {
                CHECK(jacobi_balance[p].emitted[c] == expected_balance.emitted[c]);
                CHECK(jacobi_balance[p].absorbed[c] == expected_balance.absorbed[c]);
                CHECK(jacobi_balance[p].escaped[c] == expected_balance.escaped[c]);
            }
        }
    }
}
