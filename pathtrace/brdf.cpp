#include "pathtrace/brdf.h"

#include "core/frame.h"
#include "core/sampling.h"

#include <cmath>

namespace lambert::pathtrace {

Phong::Phong(const Material &m) : rho_d_(m.rho), rho_s_(m.rho_s), n_(m.phong_exponent) {
    const double p_d = max_component(rho_d_), p_s = max_component(rho_s_);
    const double S = std::max(1.0, p_d + p_s);
    P_d_ = p_d / S;
    P_s_ = p_s / S;
}

RGB Phong::eval(const Vector3 &wo, const Vector3 &wi) const {
    if (wo.z <= 0 || wi.z <= 0) return RGB(0.0);
    RGB f = rho_d_ * kInvPi;
    if (P_s_ > 0) {
        const double c = glm::dot(reflect_local(wo), wi);
        if (c > 0) f += rho_s_ * ((n_ + 2) * 0.5 * kInvPi * std::pow(c, n_));
    }
    return f;
}

double Phong::pdf(const Vector3 &wo, const Vector3 &wi) const {
    if (wo.z <= 0 || wi.z <= 0) return 0;
    double p = P_d_ * wi.z * kInvPi;
    if (P_s_ > 0) {
        const Frame lobe = Frame::from_normal(reflect_local(wo));
        p += P_s_ * warp::square_to_phong_lobe_pdf(lobe.to_local(wi), n_);
    }
    return p;
}

PhongSample Phong::sample(const Vector3 &wo, double u_choice, Point2 u) const {
    PhongSample s;
    if (wo.z <= 0) return s;
    if (u_choice < P_d_) {
        s.lobe = PhongSample::Lobe::diffuse;
        s.wi = warp::square_to_cosine_hemisphere(u);
        if (s.wi.z <= 0) return PhongSample{};
        s.lobe_weight = rho_d_ / P_d_;  // (ρ_d/π)·cos θ / (P_d · cos θ/π)
    } else if (u_choice < P_d_ + P_s_) {
        s.lobe = PhongSample::Lobe::glossy;
        const Frame lobe = Frame::from_normal(reflect_local(wo));
        s.wi = lobe.to_world(warp::square_to_phong_lobe(u, n_));
        if (s.wi.z <= 0) return PhongSample{};  // under the horizon: the lecture's zero
        // ρ_s (n+2)/(2π) cos^n α · cos θ_i / (P_s (n+1)/(2π) cos^n α)
        s.lobe_weight = rho_s_ * ((n_ + 2) / (n_ + 1) * s.wi.z / P_s_);
    } else {
        return s;  // absorbed
    }
    s.pdf = pdf(wo, s.wi);
    s.mixture_weight = s.pdf > 0 ? eval(wo, s.wi) * (s.wi.z / s.pdf) : RGB(0.0);
    return s;
}

}  // namespace lambert::pathtrace
