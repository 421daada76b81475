#!/usr/bin/env python3
"""Makes OUTDIR/report.html from what `lambert compare` wrote there: metrics.json, the two
renders (PNG), and the maps (NumPy .npy). One self-contained page: every image and plot is
embedded as a data URI. Plots and false-colour maps are made with matplotlib (perceptually
uniform colour maps: viridis for magnitudes; coolwarm, Moreland's balanced diverging map, for
signed differences). Usage: report.py OUTDIR"""

import base64
import html
import io
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def data_uri_png(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def figure_uri(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return data_uri_png(buf.getvalue())


def file_uri(path: str) -> str:
    with open(path, "rb") as f:
        return data_uri_png(f.read())


def fmt(x, digits=4):
    if x is None or (isinstance(x, float) and (math.isnan(x) or math.isinf(x))):
        return "—"
    if isinstance(x, (list, tuple)):
        return " / ".join(fmt(v, digits) for v in x)
    if isinstance(x, int):
        return str(x)
    return f"{x:.{digits}g}"


def map_figure(values, title, label, cmap, symmetric):
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        finite = np.zeros(1)
    if symmetric:
        v = float(np.percentile(np.abs(finite), 99)) or 1e-12
        im = ax.imshow(values, cmap=cmap, vmin=-v, vmax=v, interpolation="nearest")
    else:
        v = float(np.percentile(finite, 99)) or 1e-12
        im = ax.imshow(values, cmap=cmap, vmin=0, vmax=v, interpolation="nearest")
    cmap_obj = im.get_cmap()
    cmap_obj.set_bad("#888888")
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    bar = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    bar.set_label(label)
    return figure_uri(fig)


def convergence_figure(conv):
    fig, ax = plt.subplots(figsize=(5.2, 4.0))
    for key, name, marker in (("steps", "stratified", "o"), ("independent_steps", "independent", "s")):
        steps = conv.get(key, [])
        spp = np.array([s["spp"] for s in steps], dtype=float)
        rmse = np.array([s["rmse"] for s in steps], dtype=float)
        ok = rmse > 0
        if ok.sum() < 2:
            continue
        b, a = np.polyfit(np.log(spp[ok]), np.log(rmse[ok]), 1)
        line = ax.loglog(spp, rmse, marker + "-", label=f"{name} pixel samples: slope {b:.3f}")[0]
        ax.loglog(spp, np.exp(a) * spp ** b, "--", color=line.get_color(), alpha=0.6)
        if key == "independent_steps":
            ax.loglog(spp, rmse[ok][0] * (spp / spp[ok][0]) ** -0.5, ":", color="gray", label="slope −1/2")
    slope = conv.get("slope")
    ax.set_xlabel("samples per pixel")
    ax.set_ylabel("RMSE against the reference (W m⁻² sr⁻¹)")
    ax.set_title(f"Path tracer convergence (reference {conv['reference_spp']} spp)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return figure_uri(fig), slope


def refinement_figure(ref):
    levels = ref["levels"]
    h = np.array([l["h"] if l["h"] and math.isfinite(l["h"]) else float("nan") for l in levels], dtype=float)
    x = h if np.all(np.isfinite(h)) else np.array([l["patches"] for l in levels], dtype=float) ** -0.5
    fig, ax = plt.subplots(figsize=(5.2, 4.0))
    ax.loglog(x, [l["relative_rms_difference"] for l in levels], "o-", label="radiosity − path tracer")
    ax.loglog(x, [max(l["relative_discretisation_error"], 1e-12) for l in levels], "s-", label="discretisation (noise removed)")
    ax.loglog(x, [l["relative_rms_noise"] for l in levels], "^:", label="path-tracer noise (its σ)")
    ax.set_xlabel("patch size h" if np.all(np.isfinite(h)) else "1/√patches")
    ax.set_ylabel("relative RMS over patches")
    ax.set_title(f"Mesh refinement (slope {fmt(ref.get('slope'), 3)})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return figure_uri(fig)


def zscore_figure(z):
    fig, ax = plt.subplots(figsize=(5.2, 4.0))
    finite = z[np.isfinite(z)].ravel()
    clipped = np.clip(finite, -8, 8)
    ax.hist(clipped, bins=80, range=(-8, 8), density=True, color="#3b6ea8", label="pixels (largest |z| of R, G, B)")
    t = np.linspace(-8, 8, 400)
    ax.set_xlabel("z = (radiosity − path tracer) / σ")
    ax.set_ylabel("density")
    ax.axvline(-3, color="gray", ls=":")
    ax.axvline(3, color="gray", ls=":")
    ax.set_title("Per-pixel z-scores (clipped to ±8)")
    ax.legend()
    return figure_uri(fig)


def table(rows, header):
    out = ["<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr></thead><tbody>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: report.py OUTDIR")
    d = sys.argv[1]
    with open(os.path.join(d, "metrics.json")) as f:
        m = json.load(f)
    files = m["files"]
    diff = np.load(os.path.join(d, files["difference"]))
    rel = np.load(os.path.join(d, files["relative_error"]))
    z = np.load(os.path.join(d, files["zscore"]))
    luma = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
    diff_y = diff @ luma

    img = m["image"]
    s = m["settings"]
    warning = "" if m.get("error_bars_reliable", True) else \
        f'<p class="note" style="color: #a00"><b>The error bars cannot be trusted here:</b> {html.escape(m["error_bars_note"])}.</p>\n'

    diff_uri = map_figure(diff_y, "Signed difference, luminance", "radiosity − path tracer (W m⁻² sr⁻¹)", "coolwarm", True)
    rel_uri = map_figure(rel, "Relative error |ΔY| / Y", "relative error (grey: black pixels)", "viridis", False)
    conv_uri, conv_slope = convergence_figure(m["pathtracer_convergence"])
    ref_uri = refinement_figure(m["refinement"])
    z_uri = zscore_figure(z)

    image_rows = [
        ["RMSE (R / G / B)", fmt(img["rmse"])],
        ["RMSE, all channels", fmt(img["rmse_all"])],
        ["relative MSE Σ(R−P)² / ΣP²", fmt(img["relative_mse"])],
        ["mean signed difference (R / G / B)", fmt(img["mean_signed_difference"])],
        ["± 95% confidence (R / G / B)", fmt(img["mean_signed_difference_ci95"])],
        ["pixel values within 3σ (noise alone would give)",
         f"{100 * img['within_3sigma']:.2f} % ({100 * img['within_3sigma_expected']:.2f} %: Student's t, {s['batches'] - 1} degrees of freedom)"],
        ["pixels", fmt(img["pixels"])],
    ]
    p = m["patches"]
    patch_rows = [
        ["patches", fmt(p["patches"])],
        ["patch values within 3σ (noise alone would give)", f"{100 * p['within_3sigma']:.2f} % ({100 * p['within_3sigma_expected']:.2f} %)"],
        ["RMS z-score", fmt(p["rms_z"])],
        ["relative RMS difference", fmt(p["relative_rms_difference"])],
        ["relative RMS noise of the estimates", fmt(p["relative_rms_noise"])],
    ]
    worst_rows = [[w["id"], w["surface"], fmt(w["centroid"], 4), fmt(w["B_radiosity"]), fmt(w["B_pathtrace"]), fmt(w["stderr"], 2), fmt(w["z"], 3)]
                  for w in p.get("worst", [])]
    ref_rows = [[fmt(l["h"]), l["patches"], l.get("solver", s["solver"]), fmt(l["relative_rms_difference"]),
                 fmt(l["relative_rms_noise"]), fmt(l["relative_discretisation_error"]), f"{100 * l['within_3sigma']:.1f} %"]
                for l in m["refinement"]["levels"]]
    # The renders and the per-patch table are of the finest level (its leaf elements where the
    # hierarchy solved it).
    shown = m["refinement"]["levels"][p.get("level", 0)]
    shown_caption = f"h = {fmt(shown['h'])}, {p['patches']} patches"
    if "hierarchical" in shown:
        shown_caption += f", hierarchical: {shown['hierarchical']['nodes']['leaves']} leaf elements"
    shown_caption += f", {s['shading']} shading"
    conv = m["pathtracer_convergence"]
    conv_rows = [[c["spp"], fmt(c["rmse"]), fmt(i["rmse"])]
                 for c, i in zip(conv["steps"], conv.get("independent_steps", conv["steps"]))]

    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Lambert: radiosity against the path tracer — {html.escape(m.get('scene_name') or m['scene'])}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; line-height: 1.45; }}
h1 {{ font-size: 1.5em; }} h2 {{ font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ddd; }}
.row {{ display: flex; flex-wrap: wrap; gap: 1.5em; align-items: flex-start; }}
figure {{ margin: 0; }} figcaption {{ font-size: 0.9em; color: #555; text-align: center; }}
img.render {{ width: 384px; image-rendering: pixelated; border: 1px solid #ccc; }}
table {{ border-collapse: collapse; font-size: 0.92em; }} td, th {{ border: 1px solid #ddd; padding: 0.25em 0.6em; text-align: right; }}
th {{ background: #f4f4f4; }} td:first-child {{ text-align: left; }}
.note {{ color: #555; font-size: 0.9em; max-width: 60em; }}
</style></head><body>
<h1>Radiosity against the path tracer: {html.escape(m.get('scene_name') or m['scene'])}</h1>
<p class="note">{s['width']} × {s['height']} pixels, {s['spp']} samples per pixel in {s['batches']} batches, {html.escape(s['filter'])} filter,
integrator {html.escape(s['integrator'])}; form factors {html.escape(s['form_factor_method'])}, solver {html.escape(s['solver'])},
{html.escape(s['shading'])} shading; {s['patch_samples']} path-traced samples per patch; seed {s['seed']}. Same camera, film, filter and units
(radiance in W m⁻² sr⁻¹). Timings are in timings.json beside this page.</p>
{warning}
<h2>The two renders</h2>
<div class="row">
<figure><img class="render" alt="radiosity render" src="{file_uri(os.path.join(d, files['radiosity']))}"><figcaption>Radiosity ({html.escape(shown_caption)})</figcaption></figure>
<figure><img class="render" alt="path-traced render" src="{file_uri(os.path.join(d, files['pathtrace']))}"><figcaption>Path tracer ({html.escape(s['integrator'])})</figcaption></figure>
</div>

<h2>Differences</h2>
<div class="row">
<figure><img alt="signed difference map" src="{diff_uri}"><figcaption>Signed difference in luminance</figcaption></figure>
<figure><img alt="relative error heat map" src="{rel_uri}"><figcaption>Relative error heat map</figcaption></figure>
<figure><img alt="z-score histogram" src="{z_uri}"><figcaption>Differences in units of the per-pixel σ</figcaption></figure>
</div>
<div class="row"><div>{table(image_rows, ["image metric", "value"])}</div>
<p class="note">{html.escape(img['note'])}</p></div>

<h2>Per patch</h2>
<div class="row"><div>{table(patch_rows, ["per-patch metric", "value"])}</div>
<div>{table(worst_rows, ["patch", "surface", "centroid", "B radiosity", "B path tracer", "σ", "z"])}</div></div>
<p class="note">B in W/m² per channel; the path tracer's per-patch estimate B = E + ρ·H from points on the patch, with its standard error σ;
z = (B_radiosity − B_pathtrace)/σ, the largest of the three channels. Worst patches first.</p>

<h2>Convergence</h2>
<div class="row">
<figure><img alt="path tracer convergence plot" src="{conv_uri}"><figcaption>Path tracer: fitted slopes {fmt(conv_slope, 3)} stratified, {fmt(m['pathtracer_convergence'].get('independent_slope'), 3)} independent (plain Monte Carlo: −½)</figcaption></figure>
<figure><img alt="mesh refinement plot" src="{ref_uri}"><figcaption>Radiosity under refinement against the per-patch estimates</figcaption></figure>
</div>
<div class="row"><div>{table(conv_rows, ["spp", "RMSE stratified", "RMSE independent"])}</div>
<div>{table(ref_rows, ["h", "patches", "solver", "rel. RMS difference", "rel. noise", "rel. discretisation", "within 3σ"])}</div></div>
<p class="note">{html.escape(m['refinement']['note'])}. {html.escape(m['pathtracer_convergence']['note'])}.</p>
</body></html>
"""
    target = os.path.join(d, "report.html")
    tmp = target + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(page)
    os.replace(tmp, target)


if __name__ == "__main__":
    main()
