// Validation shared by the loaders. Each check throws InputError(where, what was expected).
#pragma once

#include "meshing/scene.h"

#include <string>

namespace lambert {

/// Relative planarity tolerance: the largest distance of a vertex from the polygon's plane,
/// divided by the polygon's diameter.
inline constexpr double kPlanarityTolerance = 1e-6;

/// A face: ≥ 3 finite vertices, no zero-length edge, non-zero area, planar, not
/// self-intersecting; holes likewise, in its plane and inside it.
void validate_polygon(const Polygon &polygon, const std::string &where);
/// ρ, ρ_s ∈ [0,1) per channel, E ≥ 0 and finite, ρ + ρ_s ≤ 1, Phong exponent ≥ 0.
void validate_material(const Material &material, const std::string &where);
/// At least one surface with a face; unique surface names; every surface's power E · A / (1 − ρ)
/// and the scene's sum of them at most 1e150. Warns on stderr (not an error) of faces that
/// coincide: the same corners, in any order, facing the same way (F is 0 between them, and the
/// path tracer's rays meet either); back to back they are a contact, and no warning.
void validate_scene(const Scene &scene);
/// A camera built in code (the Python module's): finite position, look_at and up, look_at not
/// the position, up not along the view, fov_y_deg in (0, 180), width and height in [1, 65536],
/// aperture and focus distance ≥ 0, shutter open ≤ close. `where` names the camera.
void validate_camera(const Camera &camera, const std::string &where);

}  // namespace lambert
