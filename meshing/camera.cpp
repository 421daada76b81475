#include "meshing/camera.h"

#include "core/sampling.h"

namespace lambert {

CameraModel::CameraModel(const Camera &camera) : camera_(camera) {
    forward_ = glm::normalize(camera.look_at - camera.position);
    // Right-handed: looking along +z with y up, image right is −x (the Cornell box's red wall,
    // at x ≈ 556, is on the left).
    right_ = glm::normalize(glm::cross(forward_, camera.up));
    up_ = glm::cross(right_, forward_);
    tan_half_fov_ = std::tan(0.5 * camera.fov_y_deg * kPi / 180.0);
    focus_distance_ = camera.focus_distance > 0 ? camera.focus_distance : glm::length(camera.look_at - camera.position);
}

bool CameraModel::project(const Point3 &p, const Point3 &lens_point, Point2 &film, double &film_per_solid_angle) const {
    Vector3 w = p - lens_point;
    const double length = glm::length(w);
    if (!(length > 0)) return false;
    w /= length;
    const double cos_theta = glm::dot(w, forward_);
    if (cos_theta <= 0) return false;
    // The pinhole ray through the point where this ray meets the plane of focus (a thin lens
    // maps every ray through a film point to that point); for a pinhole, p itself.
    Vector3 d = w;
    if (camera_.aperture_radius > 0) d = glm::normalize(lens_point + w * (focus_distance_ / cos_theta) - camera_.position);
    const double z = glm::dot(d, forward_);
    if (z <= 0) return false;
    const double aspect = static_cast<double>(camera_.width) / camera_.height;
    const double sx = glm::dot(d, right_) / z, sy = glm::dot(d, up_) / z;
    film.x = (sx / (tan_half_fov_ * aspect) + 1.0) * 0.5 * camera_.width;
    film.y = (1.0 - sy / tan_half_fov_) * 0.5 * camera_.height;
    if (!(film.x >= 0 && film.x < camera_.width && film.y >= 0 && film.y < camera_.height)) return false;
    const double d_f = 0.5 * camera_.height / tan_half_fov_;  // film distance in pixels
    film_per_solid_angle = d_f * d_f / (cos_theta * cos_theta * cos_theta);
    return true;
}

CameraRay CameraModel::generate(Point2 film, Point2 lens, double time) const {
    const double aspect = static_cast<double>(camera_.width) / camera_.height;
    const double sx = (2.0 * film.x / camera_.width - 1.0) * tan_half_fov_ * aspect;
    const double sy = (1.0 - 2.0 * film.y / camera_.height) * tan_half_fov_;
    Vector3 d = glm::normalize(forward_ + sx * right_ + sy * up_);
    Point3 o = camera_.position;
    if (camera_.aperture_radius > 0) {
        // Thin lens: every ray through the lens point meets the pinhole ray on the focal plane.
        const Point3 focus = o + d * (focus_distance_ / glm::dot(d, forward_));
        const Point2 p = warp::square_to_uniform_disk_concentric(lens) * camera_.aperture_radius;
        o += p.x * right_ + p.y * up_;
        d = glm::normalize(focus - o);
    }
    return {o, d, camera_.shutter_open + time * (camera_.shutter_close - camera_.shutter_open)};
}

}  // namespace lambert
