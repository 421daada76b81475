#include "formfactor/hemisphere/redistribution.h"

#include <algorithm>

namespace lambert::formfactor::hemisphere {

Redistribution redistribute(double correction, std::span<const std::pair<double, double>> entries) {
    Redistribution r;
    r.correction = correction;
    double first = 0, second = 0;  // Σ of the entries' weights
    for (const auto &[F, E] : entries) first += r.first_weight(F, E), second += r.second_weight(F, E);
    // Scales such that Σ shares = correction where the values allow (≤ 1 where they are taken).
    auto scale = [&](double amount, double budget) { return budget <= 0 ? 0.0 : amount > 0 ? std::min(1.0, amount / budget) : amount / budget; };
    r.s1 = scale(correction, first);
    r.s2 = scale(correction - r.s1 * first, second);
    return r;
}

}  // namespace lambert::formfactor::hemisphere
