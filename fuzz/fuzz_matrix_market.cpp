// Matrix Market form-factor files, as `lambert radiosity --ff` reads them.
#include "formfactor/formfactor.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const auto path = lambert::fuzz::write_scratch("fuzz.mtx", std::string_view(reinterpret_cast<const char *>(data), size));
    return lambert::fuzz::expect_input_error_only([&] { lambert::formfactor::read_matrix_market(path, true); });
}
