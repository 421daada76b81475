// Runs on several processes: MPI ranks when `lambert` is launched by mpirun or srun (and built
// with LAMBERT_MPI, the default where Open MPI is installed). MPI is known to this file's .cpp
// alone. Rank 0 reads, prints and writes; the others compute their share and stay silent (their
// stderr goes to /dev/null, but for an error of their own).
#pragma once

#include "formfactor/formfactor.h"
#include "radiosity/radiosity.h"
#include "radiosity/stochastic.h"

#include "core/progress.h"

#include <atomic>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace lambert::cli {

/// Why --keep-partial is refused under mpirun.
inline constexpr const char *kNoKeepPartialUnderMpi =
    "not under mpirun (Open MPI's mpirun kills every rank a second after it forwards a signal, too soon to write the rows done)";

class Ranks {
  public:
    /// MPI_Init where a launcher started this process (OMPI_COMM_WORLD_SIZE, PMI_SIZE or
    /// PMIX_RANK in the environment); one process otherwise, and without LAMBERT_MPI.
    static void init(int &argc, char **&argv);
    /// MPI_Finalize after a run that ended normally (an error exits without it: the launcher
    /// then ends every rank).
    static void finalize();
    static int rank();
    static int size();
    static bool distributed() { return size() > 1; }
    /// Where a rank other than 0 prints its own error (its stderr is /dev/null).
    static std::FILE *error_stream();
    /// Whether threads other than the main one may call MPI, one at a time (MPI_THREAD_SERIALIZED).
    static bool serialized();
};

/// The ranks as the distributed solvers see them: the stochastic solvers' rays (each rank shoots
/// every size()-th block of a pass, the tallies summed by MPI_Allreduce) and the hierarchy's
/// subtrees (each rank refines and sweeps its own, MPI_Allgatherv shares what they computed).
class MpiGroup final : public radiosity::ProcessGroup {
  public:
    std::uint32_t processes() const override { return static_cast<std::uint32_t>(Ranks::size()); }
    std::uint32_t index() const override { return static_cast<std::uint32_t>(Ranks::rank()); }
    void sum(std::span<std::int64_t> values) const override;
    void bitwise_or(std::span<std::uint64_t> bits) const override;
    std::vector<std::uint64_t> concatenate(std::span<const std::uint64_t> mine) const override;
};

/// The rows of F dealt to the ranks in blocks of about equal estimated cost (formfactor::deal_rows
/// on row_costs): gathered to rank 0, which assembles F; or, with `keep`, kept where they were
/// computed for a solve on the distributed rows, whose iterates the ranks share (Exchange).
class MpiRows final : public formfactor::RowDistribution, public radiosity::Exchange {
  public:
    MpiRows(const PatchMesh &mesh, formfactor::Method method, bool keep = false);
    bool mine(std::size_t row) const override { return owner_[row] == static_cast<std::uint32_t>(Ranks::rank()); }
    bool gather(std::vector<std::vector<formfactor::RowEntry>> &rows, std::vector<std::uint8_t> &done,
                const std::string &failure) const override;
    bool keeps_rows() const override { return keep_; }
    void agree(const std::string &failure) const override;
    std::vector<Routed> route(std::vector<Routed> entries) const override;
    void share(radiosity::Radiosity &M) const override;
    void share_rows(std::span<double> per_row) const override;
    double largest(double x) const override;
    /// Rank 0 shows every rank's rows: the others send their count (one small message at most
    /// four times a second) and their end; rank 0 reads them as its own rows finish and, after
    /// them, until every rank has ended.
    void begin_progress(const std::string &label, std::uint64_t work_here, bool enabled) const override;
    void advance_progress(std::uint64_t work) const override;
    void end_progress() const override;
    /// With rows kept on the ranks: every row's diagnostics (on rank 0, in row order; empty on the
    /// others), from the rows and their transposes, which the ranks exchange (MPI_Alltoallv).
    /// The rows of surface `left_out` (and pairs with them) are not counted.
    std::vector<formfactor::RowDiagnostics> diagnose_rows(const formfactor::FormFactors &F, const PatchMesh &mesh, int left_out) const;
    /// The entries stored on all ranks.
    std::uint64_t nonzeros(const formfactor::FormFactors &F) const;
    /// Every row, in increasing order, from the rank that holds it to rank 0: the ranks encode
    /// their rows (put(i, bytes) appends row i's) and send them a block at a time; rank 0 calls
    /// take(i, data, size) in row order and never holds more than one block of the others' rows.
    void stream_rows(const std::function<void(std::size_t, std::vector<char> &)> &put,
                     const std::function<void(std::size_t, const char *, std::size_t)> &take) const;
    /// Rank 0 writes F (and E, where `errors` is given) in row order as the ranks stream their rows.
    void stream(const formfactor::FormFactors &F, formfactor::MatrixMarketWriter *values, formfactor::MatrixMarketWriter *errors) const;
    /// formfactor::storage_for on every rank, dense only where every rank agrees (their memory
    /// budgets may differ), so that every rank sums F B in the same order.
    formfactor::Storage storage(std::size_t n, const formfactor::Options &options) const;
    /// This rank's rows and their share of the estimated cost.
    std::size_t rows_here() const { return rows_of_[static_cast<std::size_t>(Ranks::rank())].size(); }
    double cost_share_here() const { return share_; }
    /// After gather() or stream(): seconds spent waiting for the slowest rank (imbalance), then
    /// moving the rows to rank 0 (communication; streamed: and writing them), and the bytes moved.
    double wait_seconds() const { return wait_; }
    double transfer_seconds() const { return transfer_; }
    double bytes_moved() const { return bytes_; }

  private:
    /// Rank 0: reads the counts the others sent (all that are waiting), redraws; false once every rank has ended.
    bool read_progress() const;
    std::vector<std::uint32_t> owner_;
    mutable std::unique_ptr<Progress> progress_;  // rank 0's line
    mutable std::vector<std::uint64_t> reported_;  // rank 0: each rank's count as last sent (its own: done_)
    mutable std::vector<std::uint8_t> ended_;
    mutable std::uint64_t shown_ = 0;
    mutable std::atomic<std::uint64_t> done_{0};
    mutable std::atomic<std::int64_t> next_report_ns_{0};
    mutable std::mutex report_mutex_;  // one thread at a time calls MPI (MPI_THREAD_SERIALIZED)
    std::vector<std::vector<std::uint32_t>> rows_of_;  // each rank's rows, in increasing order
    bool keep_ = false;
    double share_ = 1;
    mutable double wait_ = 0, transfer_ = 0, bytes_ = 0, rows_done_at_ = 0;
};

}  // namespace lambert::cli
