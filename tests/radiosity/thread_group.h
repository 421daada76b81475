// Several processes of one distributed solve, run as threads: a radiosity::ProcessGroup whose
// collectives meet at a barrier and go through a table each process writes its row of, as MPI
// ranks meet in MPI_Allreduce and MPI_Allgatherv.
#pragma once

#include "radiosity/radiosity.h"

#include <barrier>
#include <cstdint>
#include <functional>
#include <span>
#include <thread>
#include <vector>

namespace lambert::test {

class ThreadGroup {
  public:
    /// One process of the group: pass it as the solver's sharing.
    class Member final : public radiosity::ProcessGroup {
      public:
        Member(ThreadGroup &group, std::uint32_t me) : group_(&group), me_(me) {}
        std::uint32_t processes() const override { return group_->count_; }
        std::uint32_t index() const override { return me_; }
        void sum(std::span<std::int64_t> values) const override {
            const auto all = gather(std::span<const std::uint64_t>(reinterpret_cast<const std::uint64_t *>(values.data()), values.size()));
            for (std::size_t k = 0; k < values.size(); ++k) {
                std::int64_t v = 0;
                for (const auto &row : all) v += static_cast<std::int64_t>(row[k]);
                values[k] = v;
            }
        }
        void bitwise_or(std::span<std::uint64_t> bits) const override {
            const auto all = gather(bits);
            for (std::size_t k = 0; k < bits.size(); ++k) {
                std::uint64_t v = 0;
                for (const auto &row : all) v |= row[k];
                bits[k] = v;
            }
        }
        std::vector<std::uint64_t> concatenate(std::span<const std::uint64_t> mine) const override {
            std::vector<std::uint64_t> out;
            for (const auto &row : gather(mine)) out.insert(out.end(), row.begin(), row.end());
            return out;
        }

      private:
        /// Every process's values, by process.
        std::vector<std::vector<std::uint64_t>> gather(std::span<const std::uint64_t> mine) const {
            group_->table_[me_].assign(mine.begin(), mine.end());
            group_->barrier_.arrive_and_wait();
            std::vector<std::vector<std::uint64_t>> all = group_->table_;
            group_->barrier_.arrive_and_wait();  // nobody writes the table again before everyone has read it
            return all;
        }
        ThreadGroup *group_;
        std::uint32_t me_;
    };

    explicit ThreadGroup(std::uint32_t count) : count_(count), table_(count), barrier_(count) {}

    /// run(member) on `count` threads, one per process; returns when all have.
    void run(const std::function<void(const Member &)> &body) {
        std::vector<Member> members;
        members.reserve(count_);
        for (std::uint32_t p = 0; p < count_; ++p) members.emplace_back(*this, p);
        std::vector<std::jthread> threads;
        for (std::uint32_t p = 0; p < count_; ++p) threads.emplace_back([&, p] { body(members[p]); });
    }

  private:
    std::uint32_t count_;
    std::vector<std::vector<std::uint64_t>> table_;
    std::barrier<> barrier_;
};

}  // namespace lambert::test
