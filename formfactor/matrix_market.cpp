// Matrix Market I/O (NIST; "coordinate real general"), readable by scipy.io.mmread and Eigen's
// loadMarket, and the surface matrix as CSV.
#include "core/csv.h"
#include "core/error.h"
#include "core/output_file.h"
#include "formfactor/formfactor.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace lambert::formfactor {

void write_matrix_market(const std::filesystem::path &path, const FormFactors &F, bool std_errors, const std::string &comment) {
    MatrixMarketWriter out(path, F.size(), F.nonzeros(), comment);
    for (std::size_t i = 0; i < F.size(); ++i)
        F.for_each_in_row(i, [&](std::size_t j, double Fij, double Eij) { out.entry(i, j, std_errors ? Eij : Fij); });
    out.commit();
}

MatrixMarketWriter::MatrixMarketWriter(std::filesystem::path path, std::size_t n, std::size_t nonzeros, const std::string &comment)
    : path_(std::move(path)), out_(std::make_unique<OutputFile>(path_)), expected_(nonzeros) {
    file_ = std::fopen(out_->temp_path().c_str(), "wb");
    if (!file_) throw InputError(path_.string(), "cannot write");
    std::fprintf(file_, "%%%%MatrixMarket matrix coordinate real general\n");
    std::istringstream lines(comment);
    for (std::string line; std::getline(lines, line);) std::fprintf(file_, "%% %s\n", line.c_str());
    std::fprintf(file_, "%zu %zu %zu\n", n, n, nonzeros);
}

MatrixMarketWriter::~MatrixMarketWriter() {
    if (file_) std::fclose(file_);  // not committed: the OutputFile removes the temporary file
}

void MatrixMarketWriter::entry(std::size_t i, std::size_t j, double value) {
    std::fprintf(file_, "%zu %zu %.17g\n", i + 1, j + 1, value);
    ++written_;
}

void MatrixMarketWriter::commit() {
    if (written_ != expected_)
        throw std::logic_error(path_.string() + ": " + std::to_string(written_) + " entries written, " + std::to_string(expected_) + " announced");
    const bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
    std::fclose(file_);
    file_ = nullptr;
    if (!ok) throw InputError(path_.string(), "write failed");
    out_->commit();
}

Eigen::SparseMatrix<double, Eigen::RowMajor> read_matrix_market(const std::filesystem::path &path, bool form_factors) {
    std::ifstream in(path);
    if (!in) throw InputError(path.string(), std::filesystem::exists(path) ? "cannot open file" : "no such file");
    std::error_code size_error;
    const auto text_size = static_cast<unsigned long>(std::filesystem::file_size(path, size_error));
    std::string line;
    int line_no = 0;
    auto where = [&] { return path.string() + ":" + std::to_string(line_no); };
    if (!std::getline(in, line)) throw InputError(path.string(), "empty file (expected a Matrix Market matrix)");
    ++line_no;
    std::istringstream banner(line);
    std::string mm, object, format, field, symmetry;
    banner >> mm >> object >> format >> field >> symmetry;
    if (mm != "%%MatrixMarket" || object != "matrix" || format != "coordinate" || (field != "real" && field != "double") ||
        (symmetry != "general" && symmetry != "symmetric"))
        throw InputError(where(), "expected '%%MatrixMarket matrix coordinate real general'");
    long rows = -1, cols = -1, entries = -1;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.empty() || line[0] == '%') continue;
        std::istringstream size(line);
        if (!(size >> rows >> cols >> entries) || rows < 0 || cols < 0 || entries < 0)
            throw InputError(where(), "expected 'rows columns entries'");
        // Each entry takes a line of at least 6 bytes ("1 1 0\n"); a size no file could hold is
        // an error, not an allocation (fuzzing found a count that threw std::length_error).
        if (rows > 100'000'000 || cols > 100'000'000 || static_cast<unsigned long>(entries) > text_size / 6 + 1)
            throw InputError(where(), "a " + std::to_string(rows) + " × " + std::to_string(cols) + " matrix with " + std::to_string(entries) +
                                          " entries is more than the file holds (expected 'rows columns entries', at most 10^8 rows)");
        break;
    }
    if (rows < 0) throw InputError(path.string(), "no size line (expected 'rows columns entries')");
    // A symmetric matrix is square: each entry (i, j) also stands for (j, i) (found by fuzzing:
    // a 203 × 2 "symmetric" matrix mirrored entries outside itself).
    if (symmetry == "symmetric" && rows != cols)
        throw InputError(path.string(), "a symmetric matrix of " + std::to_string(rows) + " × " + std::to_string(cols) + " (expected a square one)");
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(entries));
    for (long k = 0; k < entries; ++k) {
        if (!std::getline(in, line)) throw InputError(path.string(), "truncated: " + std::to_string(k) + " of " + std::to_string(entries) + " entries");
        ++line_no;
        std::istringstream e(line);
        long i, j;
        std::string token;
        if (!(e >> i >> j >> token)) throw InputError(where(), "expected 'row column value'");
        char *end = nullptr;
        const double v = std::strtod(token.c_str(), &end);
        if (*end != '\0' || !std::isfinite(v)) throw InputError(where(), "expected a finite number, found '" + token + "'");
        if (form_factors && v < 0)
            throw InputError(where(), "negative form factor F(" + std::to_string(i) + ", " + std::to_string(j) + ") = " + token +
                                          " (expected F ≥ 0)");
        if (i < 1 || i > rows || j < 1 || j > cols)
            throw InputError(where(), "entry (" + std::to_string(i) + ", " + std::to_string(j) + ") outside the " +
                                          std::to_string(rows) + " × " + std::to_string(cols) + " matrix");
        triplets.emplace_back(static_cast<int>(i - 1), static_cast<int>(j - 1), v);
        if (symmetry == "symmetric" && i != j) triplets.emplace_back(static_cast<int>(j - 1), static_cast<int>(i - 1), v);
    }
    Eigen::SparseMatrix<double, Eigen::RowMajor> M(rows, cols);
    M.setFromTriplets(triplets.begin(), triplets.end());
    return M;
}

void write_surface_csv(const std::filesystem::path &matrix_path, const std::filesystem::path &areas_path, const SurfaceMatrix &S,
                       const std::filesystem::path &errors_path) {
    // The last column, sky: what leaves surface G and meets no surface, 1 − Σ_H F_GH (0 in a
    // closed enclosure up to rounding); its error, Σ_H E_GH, bounds the row's (linear, as the
    // exact methods' errors add; for the sampled methods' independent errors it is generous).
    auto matrix_text = [&](const Eigen::MatrixXd &M, bool errors) {
        // Each number in its shortest exact form (csv_number): the file reads back as the same doubles.
        std::ostringstream os;
        os << "surface";
        for (const std::string &name : S.names) os << "," << csv_field(name);
        os << ",sky\n";
        for (Eigen::Index g = 0; g < M.rows(); ++g) {
            os << csv_field(S.names[g]);
            double sum = 0;
            for (Eigen::Index h = 0; h < M.cols(); ++h) os << "," << csv_number(M(g, h)), sum += M(g, h);
            os << "," << csv_number(errors ? sum : 1 - sum) << "\n";
        }
        return os.str();
    };
    write_text_file(matrix_path, matrix_text(S.F, false));
    if (!errors_path.empty()) write_text_file(errors_path, matrix_text(S.E, true));
    std::ostringstream os;
    os.precision(17);
    os << "surface,area\n";
    for (std::size_t g = 0; g < S.names.size(); ++g) os << csv_field(S.names[g]) << "," << S.areas[g] << "\n";
    write_text_file(areas_path, os.str());
}

}  // namespace lambert::formfactor
