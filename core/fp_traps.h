// Debug test builds trap floating-point exceptions where they happen (tests/main.cpp). Code
// that computes with infinities and NaNs on purpose (Embree: empty bounds, rays parallel to a
// slab; a test of an overflow) masks the traps for a scope and restores them on the way out.
// Release builds have no traps, and this is nothing there.
#pragma once

#include <cfenv>  // first: it defines __GLIBC__, which the tests below read (the same class in every file)

#if !defined(NDEBUG) && defined(__GLIBC__)
#include <fenv.h>  // feenableexcept, fedisableexcept (GNU)
#endif

namespace lambert {

class FpTrapsOff {
  public:
#if !defined(NDEBUG) && defined(__GLIBC__)
    FpTrapsOff() {
        if (saved_) fedisableexcept(saved_);
    }
    ~FpTrapsOff() {
        if (saved_) {
            feclearexcept(FE_ALL_EXCEPT);
            feenableexcept(saved_);
        }
    }
#else
    FpTrapsOff() {}  // user-provided: a scope's guard, not an unused variable
#endif
    FpTrapsOff(const FpTrapsOff &) = delete;
    FpTrapsOff &operator=(const FpTrapsOff &) = delete;

  private:
#if !defined(NDEBUG) && defined(__GLIBC__)
    int saved_ = fegetexcept();
#endif
};

}  // namespace lambert
