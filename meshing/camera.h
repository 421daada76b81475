// The scene's camera as a ray generator: a pinhole, or a thin lens (aperture radius, focus
// distance) for depth of field, and a time in the shutter interval for motion blur. Film
// coordinates are pixels, x to the right, y down (core/film.h); the vertical field of view
// spans the image height.
#pragma once

#include "meshing/scene.h"

namespace lambert {

struct CameraRay {
    Point3 origin;
    Vector3 direction;  // unit
    double time = 0;    // seconds
};

class CameraModel {
  public:
    explicit CameraModel(const Camera &camera);
    /// The ray through film point `film`; `lens` ∈ [0,1)² picks the point on the lens
    /// (ignored for a pinhole), `time` ∈ [0,1) the moment in the shutter interval.
    CameraRay generate(Point2 film, Point2 lens = {0.5, 0.5}, double time = 0) const;
    /// The film point whose rays through lens point `lens_point` (the ray origin that generate()
    /// returned) pass through world point p, and dA_film/dω there (pixels² per steradian,
    /// d_f²/cos³θ for a film at distance d_f pixels and θ the ray's angle to the optical axis):
    /// what joins a light subpath to the camera. False when p is behind the camera or off the film.
    bool project(const Point3 &p, const Point3 &lens_point, Point2 &film, double &film_per_solid_angle) const;
    /// Film area in pixels² (the density of a uniformly chosen film point is its inverse).
    double film_area() const { return static_cast<double>(camera_.width) * camera_.height; }
    int width() const { return camera_.width; }
    int height() const { return camera_.height; }

  private:
    Camera camera_;
    Vector3 forward_, right_, up_;
    double tan_half_fov_, focus_distance_;
};

}  // namespace lambert
