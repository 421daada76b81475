// The modified Phong BRDF (Lafortune & Willems 1994), as the lecture gives it:
//   f_r(ω_o, ω_i) = ρ_d/π + ρ_s·(n+2)/(2π)·cos^n α,   α the angle between ω_i and the ideal
// reflection of ω_o. With ρ_d + ρ_s ≤ 1 it conserves energy: its directional albedo is at most
// 1, exactly ρ_d + ρ_s at normal incidence (less elsewhere, where the lobe dips below the
// horizon). Directions are in the local frame (z = the normal), pointing away from the surface.
//
// Sampling is the lecture's choice of interaction: p_d = max(ρ_d), p_s = max(ρ_s),
// S = max(1, p_d + p_s); diffuse with probability p_d/S (cosine-weighted), glossy with p_s/S
// (the cos^n lobe about the reflection, pdf (n+1)/(2π)·cos^n α), absorbed otherwise: that is
// the Russian roulette. Two weights for the same choice:
//   `lobe_weight`    f_lobe·cos θ_i / (P_lobe · pdf_lobe), the lecture's (ρ_d/P_d for diffuse);
//   `mixture_weight` f_r·cos θ_i / pdf, with pdf = P_d·pdf_d + P_s·pdf_s (one-sample MIS over
//                    the two lobes), what path-mis and bdpt use; `pdf` is that density.
#pragma once

#include "core/math.h"
#include "meshing/scene.h"

namespace lambert::pathtrace {

struct PhongSample {
    enum class Lobe { diffuse, glossy, absorbed } lobe = Lobe::absorbed;
    Vector3 wi{0.0};
    RGB lobe_weight{0.0}, mixture_weight{0.0};
    double pdf = 0;  // solid angle, of the mixture (absorption excluded: the densities sum to 1 − P_absorb)
};

class Phong {
  public:
    explicit Phong(const Material &m);
    RGB eval(const Vector3 &wo, const Vector3 &wi) const;
    /// Mixture density of sampling wi given wo (solid angle).
    double pdf(const Vector3 &wo, const Vector3 &wi) const;
    /// u_choice picks the interaction, u the direction.
    PhongSample sample(const Vector3 &wo, double u_choice, Point2 u) const;
    double p_diffuse() const { return P_d_; }
    double p_glossy() const { return P_s_; }
    bool black() const { return P_d_ == 0 && P_s_ == 0; }

  private:
    RGB rho_d_, rho_s_;
    double n_ = 0;
    double P_d_ = 0, P_s_ = 0;  // probabilities of the diffuse and glossy interactions
};

/// The ideal mirror reflection of w about the local z axis.
inline Vector3 reflect_local(const Vector3 &w) { return {-w.x, -w.y, w.z}; }

}  // namespace lambert::pathtrace
