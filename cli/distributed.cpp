#include "cli/distributed.h"

#include "core/error.h"
#include "core/interrupt.h"
#include "formfactor/estimators.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <type_traits>
#include <unistd.h>

#ifdef LAMBERT_MPI
#include <mpi.h>
#endif

namespace lambert::cli {

namespace {
int g_rank = 0, g_size = 1;
bool g_mpi = false, g_serialized = false;
constexpr int kProgressTag = 71, kEndTag = 72;
std::FILE *g_errors = stderr;

bool launched() {
    for (const char *v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
        if (std::getenv(v)) return true;
    return false;
}
}  // namespace

void Ranks::init(int &argc, char **&argv) {
#ifdef LAMBERT_MPI
    if (!launched()) return;
    int provided = 0;
    // The main thread calls MPI, and while the rows are computed TBB's threads send their
    // progress, one at a time (MpiRows::advance_progress).
    MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
    g_mpi = true;
    g_serialized = provided >= MPI_THREAD_SERIALIZED;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    if (g_rank != 0) {
        // Progress, notes and warnings once, from rank 0; a rank's own error still gets out.
        g_errors = fdopen(dup(STDERR_FILENO), "w");
        if (!std::freopen("/dev/null", "w", stderr)) g_errors = stderr;
    }
#else
    (void)argc, (void)argv;
#endif
}

void Ranks::finalize() {
#ifdef LAMBERT_MPI
    if (g_mpi) MPI_Finalize();
#endif
}

int Ranks::rank() { return g_rank; }
int Ranks::size() { return g_size; }
std::FILE *Ranks::error_stream() { return g_errors; }
bool Ranks::serialized() { return g_serialized; }

namespace {
#ifdef LAMBERT_MPI
int message_size(std::size_t bytes, const char *what) {
    if (bytes > static_cast<std::size_t>(INT32_MAX))
        throw ResourceError("rank " + std::to_string(g_rank) + ": " + what + " take " + std::to_string(bytes) +
                            " bytes, more than one MPI message carries (2 GB): use more ranks");
    return static_cast<int>(bytes);
}
#endif
}  // namespace

void MpiGroup::sum(std::span<std::int64_t> values) const {
#ifdef LAMBERT_MPI
    if (g_size > 1) MPI_Allreduce(MPI_IN_PLACE, values.data(), message_size(values.size(), "a tally"), MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
#else
    (void)values;
#endif
}

void MpiGroup::bitwise_or(std::span<std::uint64_t> bits) const {
#ifdef LAMBERT_MPI
    if (g_size > 1) MPI_Allreduce(MPI_IN_PLACE, bits.data(), message_size(bits.size(), "a tally"), MPI_UINT64_T, MPI_BOR, MPI_COMM_WORLD);
#else
    (void)bits;
#endif
}

std::vector<std::uint64_t> MpiGroup::concatenate(std::span<const std::uint64_t> mine) const {
#ifdef LAMBERT_MPI
    if (g_size > 1) {
        // Counts in 64-bit values; the whole must fit one message (2 GB) as bytes.
        std::vector<int> counts(static_cast<std::size_t>(g_size)), offsets(static_cast<std::size_t>(g_size));
        const int count = message_size(8 * mine.size(), "a rank's share of the hierarchy's values") / 8;
        MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
        std::size_t total = 0;
        for (std::size_t r = 0; r < counts.size(); ++r) offsets[r] = static_cast<int>(total), total += std::size_t(counts[r]);
        message_size(8 * total, "the hierarchy's values of all ranks");
        std::vector<std::uint64_t> all(total);
        MPI_Allgatherv(mine.data(), count, MPI_UINT64_T, all.data(), counts.data(), offsets.data(), MPI_UINT64_T, MPI_COMM_WORLD);
        return all;
    }
#endif
    return {mine.begin(), mine.end()};
}

MpiRows::MpiRows(const PatchMesh &mesh, formfactor::Method method, bool keep) : keep_(keep) {
    const std::vector<double> costs = formfactor::row_costs(mesh, method);
    owner_ = formfactor::deal_rows(costs, static_cast<std::uint32_t>(Ranks::size()));
    rows_of_.resize(static_cast<std::size_t>(Ranks::size()));
    double total = 0, here = 0;
    for (std::size_t i = 0; i < costs.size(); ++i) {
        total += costs[i], here += mine(i) ? costs[i] : 0;
        rows_of_[owner_[i]].push_back(static_cast<std::uint32_t>(i));
    }
    share_ = total > 0 ? here / total : 1;
}

formfactor::Storage MpiRows::storage(std::size_t n, const formfactor::Options &options) const {
    const formfactor::Storage here = formfactor::storage_for(n, options);
#ifdef LAMBERT_MPI
    int dense = here == formfactor::Storage::dense, everywhere = 0;
    MPI_Allreduce(&dense, &everywhere, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    return everywhere ? formfactor::Storage::dense : formfactor::Storage::sparse;
#else
    return here;
#endif
}

void MpiRows::agree(const std::string &failure) const {
#ifdef LAMBERT_MPI
    // Did every rank finish? If not, every rank throws the first failed rank's error.
    const double entered = MPI_Wtime();
    int failed_rank = failure.empty() ? g_size : g_rank, first = g_size;
    MPI_Allreduce(&failed_rank, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    wait_ = MPI_Wtime() - (rows_done_at_ > 0 ? rows_done_at_ : entered);
    if (first < g_size) {
        std::string message = failure;
        int length = static_cast<int>(message.size());
        MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
        message.resize(static_cast<std::size_t>(length));
        MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
        throw ResourceError("rank " + std::to_string(first) + ": " + message);
    }
#else
    if (!failure.empty()) throw ResourceError(failure);
#endif
}

void MpiRows::begin_progress(const std::string &label, std::uint64_t work_here, bool enabled) const {
    std::uint64_t total = work_here;
#ifdef LAMBERT_MPI
    MPI_Allreduce(&work_here, &total, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
#endif
    done_ = 0, shown_ = 0;
    reported_.assign(static_cast<std::size_t>(g_size), 0);
    ended_.assign(static_cast<std::size_t>(g_size), 0);
    if (g_rank == 0) progress_ = std::make_unique<Progress>(label + ", " + std::to_string(g_size) + " ranks", total, enabled);
}

bool MpiRows::read_progress() const {
#ifdef LAMBERT_MPI
    for (;;) {
        int waiting = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &waiting, &status);
        if (!waiting || (status.MPI_TAG != kProgressTag && status.MPI_TAG != kEndTag)) break;
        std::uint64_t count = 0;
        MPI_Recv(&count, 1, MPI_UINT64_T, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        reported_[status.MPI_SOURCE] = count;
        if (status.MPI_TAG == kEndTag) ended_[status.MPI_SOURCE] = 1;
    }
#endif
    std::uint64_t all = done_.load();
    bool everyone = true;
    for (int r = 1; r < g_size; ++r) all += reported_[r], everyone = everyone && ended_[r];
    if (all > shown_) progress_->advance(all - shown_), shown_ = all;
    return !everyone;
}

void MpiRows::advance_progress(std::uint64_t work) const {
    done_ += work;
#ifdef LAMBERT_MPI
    if (!g_serialized) {
        if (g_rank == 0) progress_->advance(work), shown_ += work;
        return;
    }
    const std::int64_t now = std::chrono::steady_clock::now().time_since_epoch().count();
    std::int64_t next = next_report_ns_.load();
    if (now < next || !next_report_ns_.compare_exchange_strong(next, now + 250'000'000)) return;
    std::unique_lock lock(report_mutex_, std::try_to_lock);
    if (!lock) return;
    if (g_rank == 0) {
        read_progress();
    } else {
        const std::uint64_t count = done_.load();
        MPI_Send(&count, 1, MPI_UINT64_T, 0, kProgressTag, MPI_COMM_WORLD);
    }
#else
    progress_->advance(work);
#endif
}

void MpiRows::end_progress() const {
#ifdef LAMBERT_MPI
    rows_done_at_ = MPI_Wtime();  // the wait for the slowest rank starts here
    std::lock_guard lock(report_mutex_);
    if (g_rank != 0) {
        if (g_serialized) {
            const std::uint64_t count = done_.load();
            MPI_Send(&count, 1, MPI_UINT64_T, 0, kEndTag, MPI_COMM_WORLD);
        }
        return;
    }
    // Rank 0's rows are done: the line goes on with the others' until each has ended.
    while (g_serialized && read_progress() && !interrupt_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
#endif
    if (progress_) progress_->finish();
}

std::uint64_t MpiRows::nonzeros(const formfactor::FormFactors &F) const {
    std::uint64_t here = 0, all = 0;
    for (std::size_t i = 0; i < F.size(); ++i) F.for_each_in_row(i, [&](std::size_t, double, double) { ++here; });
    all = here;
#ifdef LAMBERT_MPI
    MPI_Allreduce(&here, &all, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
#endif
    return all;
}

std::vector<formfactor::RowDistribution::Routed> MpiRows::route(std::vector<Routed> entries) const {
#ifdef LAMBERT_MPI
    // Sorted by the rank of their row, then one MPI_Alltoallv.
    std::vector<int> send_counts(g_size, 0), send_offsets(g_size), receive_counts(g_size), receive_offsets(g_size);
    for (const Routed &e : entries) send_counts[owner_[e.row]] += static_cast<int>(sizeof(Routed));
    std::stable_sort(entries.begin(), entries.end(), [&](const Routed &a, const Routed &b) { return owner_[a.row] < owner_[b.row]; });
    std::size_t at = 0;
    for (int r = 0; r < g_size; ++r) send_offsets[r] = message_size(at, "the entries sent to other ranks' rows"), at += send_counts[r];
    message_size(at, "the entries sent to other ranks' rows");
    MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    std::size_t total = 0;
    for (int r = 0; r < g_size; ++r) receive_offsets[r] = message_size(total, "the entries received for this rank's rows"), total += receive_counts[r];
    std::vector<Routed> received(total / sizeof(Routed));
    MPI_Alltoallv(entries.data(), send_counts.data(), send_offsets.data(), MPI_BYTE, received.data(), receive_counts.data(),
                  receive_offsets.data(), MPI_BYTE, MPI_COMM_WORLD);
    return received;
#else
    return entries;
#endif
}

std::vector<formfactor::RowDiagnostics> MpiRows::diagnose_rows(const formfactor::FormFactors &F, const PatchMesh &mesh, int left_out) const {
    const std::size_t n = F.size();
    struct Row {
        std::uint64_t i;
        formfactor::RowDiagnostics d;
    };
    std::vector<Row> here;
    // Each held row i sends (j, i, F_ij) to the rank that holds row j: row j's transposed
    // entries. In kRounds rounds, each for the rows j of one range, so that a rank never holds
    // more than about a kRounds-th of its rows' transposes at once.
    constexpr std::size_t kRounds = 8;
    for (std::size_t round = 0; round < kRounds; ++round) {
        const std::size_t lo = n * round / kRounds, hi = n * (round + 1) / kRounds;
        // (i, j, F_ji) for this rank's rows i in [lo, hi), sorted by i, then j.
        const std::vector<Routed> transposed = formfactor::transposed_rows(F, *this, lo, hi);
        auto first = transposed.begin();
        for (std::uint32_t i : rows_of_[g_rank]) {  // in increasing order
            if (i < lo || i >= hi) continue;
            first = std::find_if(first, transposed.end(), [&](const Routed &e) { return e.row >= i; });
            const auto last = std::find_if(first, transposed.end(), [&](const Routed &e) { return e.row > i; });
            here.push_back({i, formfactor::diagnose_row(F, mesh, i, left_out, [&](std::size_t j) {
                                const auto it = std::lower_bound(first, last, j, [](const Routed &e, std::size_t c) { return e.column < c; });
                                return it != last && it->column == j ? it->F : 0.0;
                            })});
            first = last;
        }
    }
    static_assert(std::is_trivially_copyable_v<Row>);
    std::vector<Row> all;
#ifdef LAMBERT_MPI
    const int bytes = message_size(here.size() * sizeof here[0], "the rows' diagnostics");
    std::vector<int> counts(g_size), offsets(g_size);
    MPI_Gather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::size_t sum = 0;
    if (g_rank == 0)
        for (int r = 0; r < g_size; ++r) offsets[r] = message_size(sum, "the rows' diagnostics"), sum += counts[r];
    all.resize(sum / sizeof here[0]);
    MPI_Gatherv(here.data(), bytes, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
#else
    all = std::move(here);
#endif
    if (g_rank != 0) return {};
    std::vector<formfactor::RowDiagnostics> rows(n);
    for (const Row &r : all) rows[r.i] = r.d;
    return rows;
}

void MpiRows::stream_rows(const std::function<void(std::size_t, std::vector<char> &)> &put,
                          const std::function<void(std::size_t, const char *, std::size_t)> &take) const {
    // A block: for each of its rows, (row, bytes) and the bytes put() wrote.
    auto encode = [&](std::size_t first, std::size_t end) {
        std::vector<char> block, row;
        for (std::size_t i = first; i < end; ++i) {
            row.clear();
            put(i, row);
            const std::uint64_t header[2] = {i, row.size()};
            block.insert(block.end(), reinterpret_cast<const char *>(header), reinterpret_cast<const char *>(header) + sizeof header);
            block.insert(block.end(), row.begin(), row.end());
        }
        return block;
    };
    auto decode = [&](const std::vector<char> &block) {
        for (const char *p = block.data(), *end = p + block.size(); p < end;) {
            std::uint64_t header[2];
            std::memcpy(header, p, sizeof header);
            p += sizeof header;
            take(header[0], p, header[1]);
            p += header[1];
        }
    };
    constexpr int kBlockTag = 73;
    const std::size_t n = owner_.size();
    const auto started = std::chrono::steady_clock::now();
    bytes_ = 0;
    for (std::size_t first = 0; first < n;) {
        std::size_t end = first;
        while (end < n && owner_[end] == owner_[first]) ++end;
        const int owner = static_cast<int>(owner_[first]);
        if (g_rank == 0 && owner == 0) {
            decode(encode(first, end));
        }
#ifdef LAMBERT_MPI
        else if (g_rank == 0) {
            // Each rank sends its blocks in row order, so the one rank 0 waits for next is always
            // the one its owner is sending: no deadlock.
            MPI_Status status;
            MPI_Probe(owner, kBlockTag, MPI_COMM_WORLD, &status);
            int bytes = 0;
            MPI_Get_count(&status, MPI_BYTE, &bytes);
            std::vector<char> block(static_cast<std::size_t>(bytes));
            MPI_Recv(block.data(), bytes, MPI_BYTE, owner, kBlockTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            decode(block);
            bytes_ += bytes;
        } else if (g_rank == owner) {
            const std::vector<char> block = encode(first, end);
            MPI_Send(block.data(), message_size(block.size(), "a block of rows"), MPI_BYTE, 0, kBlockTag, MPI_COMM_WORLD);
        }
#endif
        first = end;
    }
    transfer_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

void MpiRows::stream(const formfactor::FormFactors &F, formfactor::MatrixMarketWriter *values, formfactor::MatrixMarketWriter *errors) const {
    struct Entry {
        std::uint64_t j;
        double F, E;
    };
    stream_rows(
        [&](std::size_t i, std::vector<char> &out) {
            F.for_each_in_row(i, [&](std::size_t j, double f, double e) {
                const Entry entry{j, f, e};
                out.insert(out.end(), reinterpret_cast<const char *>(&entry), reinterpret_cast<const char *>(&entry) + sizeof entry);
            });
        },
        [&](std::size_t i, const char *data, std::size_t size) {
            for (std::size_t at = 0; at < size; at += sizeof(Entry)) {
                Entry e;
                std::memcpy(&e, data + at, sizeof e);
                values->entry(i, e.j, e.F);
                if (errors) errors->entry(i, e.j, e.E);
            }
        });
}

namespace {
/// Each rank's rows, in increasing order, `width` values each (get(i, c)), to every rank (set(i,
/// c, value)): one MPI_Allgatherv.
template <class Get, class Set>
void allgather_rows(const std::vector<std::vector<std::uint32_t>> &rows_of, int width, const Get &get, const Set &set) {
#ifdef LAMBERT_MPI
    std::vector<int> counts(static_cast<std::size_t>(g_size)), offsets(static_cast<std::size_t>(g_size));
    std::size_t total = 0;
    for (int r = 0; r < g_size; ++r) {
        counts[r] = message_size(8 * width * rows_of[r].size(), "a rank's rows of the iterate") / 8;
        offsets[r] = message_size(8 * total, "the iterate's rows") / 8;
        total += std::size_t(counts[r]);
    }
    std::vector<double> mine_values, all(total);
    mine_values.reserve(static_cast<std::size_t>(counts[g_rank]));
    for (std::uint32_t i : rows_of[g_rank])
        for (int c = 0; c < width; ++c) mine_values.push_back(get(i, c));
    MPI_Allgatherv(mine_values.data(), counts[g_rank], MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    for (int r = 0; r < g_size; ++r) {
        const double *p = all.data() + offsets[r];
        for (std::uint32_t i : rows_of[r])
            for (int c = 0; c < width; ++c) set(i, c, *p++);
    }
#else
    (void)rows_of, (void)width, (void)get, (void)set;
#endif
}
}  // namespace

void MpiRows::share(radiosity::Radiosity &M) const {
    allgather_rows(rows_of_, 3, [&](std::uint32_t i, int c) { return M(i, c); }, [&](std::uint32_t i, int c, double v) { M(i, c) = v; });
}

void MpiRows::share_rows(std::span<double> per_row) const {
    allgather_rows(rows_of_, 1, [&](std::uint32_t i, int) { return per_row[i]; }, [&](std::uint32_t i, int, double v) { per_row[i] = v; });
}

double MpiRows::largest(double x) const {
#ifdef LAMBERT_MPI
    if (g_size > 1) MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
#endif
    return x;
}

bool MpiRows::gather(std::vector<std::vector<formfactor::RowEntry>> &rows, std::vector<std::uint8_t> &done, const std::string &failure) const {
    static_assert(std::is_trivially_copyable_v<formfactor::RowEntry>);
    agree(failure);
    // The other ranks' rows stream to rank 0 (stream_rows), each as its done flag and its
    // entries; rank 0's own stay where they are.
    stream_rows(
        [&](std::size_t i, std::vector<char> &out) {
            if (g_rank == 0) return;
            const char flag = static_cast<char>(done[i]);
            const char *p = reinterpret_cast<const char *>(rows[i].data());
            out.push_back(flag);
            out.insert(out.end(), p, p + rows[i].size() * sizeof(formfactor::RowEntry));
            std::vector<formfactor::RowEntry>().swap(rows[i]);
        },
        [&](std::size_t i, const char *data, std::size_t size) {
            if (mine(i)) return;
            done[i] = static_cast<std::uint8_t>(data[0]);
            rows[i].resize((size - 1) / sizeof(formfactor::RowEntry));
            std::memcpy(rows[i].data(), data + 1, size - 1);
        });
    return g_rank == 0;
}

}  // namespace lambert::cli
