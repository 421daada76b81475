// Film and pixel reconstruction filters, shared by every renderer (the radiosity renderer and
// the path tracer) so that their images compare pixel for pixel.
//
// A pixel value is the filter-weighted average of the samples around it,
//   I(p) = Σ_k w(x_k − p) L_k / Σ_k w(x_k − p),
// over samples x_k from every pixel the filter reaches (filters wider than a pixel share
// samples between neighbours). Pixel (i, j) covers [i, i+1) × [j, j+1) in film coordinates,
// x to the right and y down; its centre is (i + ½, j + ½).
//
// Splats: a sample may also add light to the film anywhere (bidirectional path tracing's
// light-tracing strategy, a light subpath joined to the camera). A splat of value C at film
// point x adds C·w(x − p)/∫w to pixel p, and the image adds Σ splats / (samples in the batch):
// C·w(x − p)/∫w is one sample's unbiased estimate of pixel p's value (C = the radiance through x
// over the density, per pixel², with which x was reached), and every sample of the batch had
// one chance to make it.
//
// Error bars: the samples are drawn in B independent batches, each a complete stratified
// (jittered) image with spp/B samples per pixel. The image is the mean of the B batch images
// and its per-pixel variance is the batch images' sample variance over B, an unbiased estimate
// of the variance of that mean (the batches are independent, each stratified on its own).
#pragma once

#include "core/image.h"
#include "core/math.h"
#include "core/rng.h"

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

namespace lambert {

struct Filter {
    enum class Type { box, gaussian } type = Type::box;
    double radius = 0.5;  // pixels; the box's half-width (0.5: one pixel)
    double sigma = 0.5;   // Gaussian standard deviation in pixels
    /// Weight at offset (dx, dy) pixels: box 1 inside the radius; Gaussian
    /// exp(−d²/2σ²) − exp(−r²/2σ²) per axis (pbrt's, shifted to reach 0 at the radius).
    double weight(double dx, double dy) const;
    /// ∫∫ weight over the plane (pixels²).
    double integral() const;
};
/// "box" or "gaussian"; the Gaussian default is radius 1.5 px, σ 0.5 px.
Filter make_filter(const std::string &name, double radius = 0, double sigma = 0);

/// Where a sample's splats go (see the header comment).
class SplatSink {
  public:
    virtual ~SplatSink() = default;
    virtual void add(Point2 film, const RGB &value) = 0;
};

/// One sample as the film hands it to the renderer.
struct FilmSample {
    Point2 film;          // film position, pixels
    int x = 0, y = 0;     // the pixel it was drawn in
    int batch = 0;        // which batch
    int index = 0;        // sample index in the pixel over all batches: batch · per_batch + stratum
    int stratum = 0;      // its cell among the batch's `strata` jittered cells of the pixel
    int strata = 1;
    std::uint64_t pixel_key = 0;  // hash(seed, x, y, batch): seeds permutations of further stratified dimensions
    SplatSink *splats = nullptr;  // set when FilmOptions::splats
};

/// Linear RGB radiance in W/(m²·sr) for one sample; `rng` is seeded by (seed, x, y, index) alone.
using SampleFn = std::function<RGB(const FilmSample &sample, Rng &rng)>;

struct FilmOptions {
    int width = 0, height = 0;
    int spp = 16;            // samples per pixel over all batches (rounded down to a multiple of batches)
    int batches = 1;         // ≥ 2 gives per-pixel variance
    double time_limit = 0;   // > 0: render batches until this many seconds have passed (at least 2)
    bool stratified = true;  // false: independent uniform positions (for comparison)
    bool splats = false;     // the samples splat (FilmSample::splats is set)
    bool keep_partial = false;  // interrupted after a complete batch: return the batches done
    std::size_t max_memory = 0;  // bytes for the film's buffers; 0: 80% of what is available (core/memory.h)
    Filter filter;
    std::uint64_t seed = 0;
    int threads = 0;          // 0: all cores
    bool progress = true;
    std::string label = "rendering";
};

struct FilmResult {
    Image image;     // the mean of the batch images
    Image variance;  // per pixel and channel, the variance of `image` (empty with one batch)
    int spp = 0, batches = 0;
    double seconds = 0;
    bool partial = false;  // interrupted (keep_partial): fewer batches than asked for
};

/// A sample returned NaN or ±∞ radiance; the message names the pixel and sample that replay it.
class NumericError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// Renders an image (see the header comment). Parallel over bands of rows, summed in a fixed
/// order: the result does not depend on the thread count. Throws NumericError on the first
/// non-finite sample, and Interrupted on a signal (core/interrupt.h) unless keep_partial and a
/// batch is complete.
FilmResult render_film(const FilmOptions &options, const SampleFn &sample);

/// The image with its variance appended as channels variance.R, variance.G, variance.B (what
/// the EXRs carry), or the image alone when there is no variance (one batch).
Image with_variance_channels(const FilmResult &result);

/// Samples per batch and the strata nx × ny they are jittered in, as render_film uses them.
struct BatchLayout {
    int per_batch = 1, nx = 1, ny = 1;
};
BatchLayout batch_layout(const FilmOptions &options);

/// Calls `visit` for every sample of pixel (x, y), exactly as render_film draws them.
void visit_pixel_samples(const FilmOptions &options, int x, int y,
                         const std::function<void(const FilmSample &, Rng &)> &visit);

}  // namespace lambert
