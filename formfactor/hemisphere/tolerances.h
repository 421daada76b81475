// Internal to formfactor/hemisphere/: the tolerances of the `hemisphere` estimator, one policy
// at two scales.
// - kSceneEps, lengths against the scene's size (its bounding-box diagonal): whether a point
//   lies on a plane, a segment touches a polygon, two chords coincide. 1e-9 is ten million times
//   a double's rounding of coordinates, and far below any feature a scene models. kLift, the
//   clip's height above patch i's plane, is the same length.
// - kRelEps, a quantity against its own scale: an area against its polygon's size, a corner's
//   distance from a line against its coordinates, a piece's area against the patch's. 1e-12 is a
//   thousand times the rounding of such computations.
// - kSameDirection: unit normals whose dot product exceeds it are one plane's (about 4.5e-5 rad).
// None of the tests these decide is an exact predicate: what lies within the tolerance counts
// as on the plane or line, a case the callers handle on its own, so rounding can move a decision
// only within the tolerance.
#pragma once

namespace lambert::formfactor::hemisphere {

inline constexpr double kSceneEps = 1e-9, kRelEps = 1e-12, kSameDirection = 1 - 1e-9;
inline constexpr double kLift = kSceneEps;        // clip height above the emitter's plane, relative to the scene's size
inline constexpr double kProbeMargin = 1e-9;      // a probe inside a projected polygon by more than this, relative
inline constexpr double kValueMargin = 1e-9;      // a child rule's value below its parent's share by more than this, relative

}  // namespace lambert::formfactor::hemisphere
