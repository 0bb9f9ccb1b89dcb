"""Monostatic RCS of a PEC rod or plate by full-wave FDTD (gprMax), both polarisations.

The peer of tests/fullwave.rs. Reads JSON on stdin:
  {"object": "link", "radius_m": a, "length_m": L}            rod along z, centred
  {"object": "plate", "size_m": [dx, dy, dz]}                  box, faces normal to x, y, z
  with "dl_m" (cell), "m": [mx, 0, mz] (integers: the plane wave's direction of travel,
  in the x-z plane), "frequencies_hz" [...], "time_window_s".
Prints JSON {"frequency_hz": [...], "rcs_v_m2": [...], "rcs_h_m2": [...]}: V with E in the
plane of incidence (x-z), H with E along y, in the backscatter direction -m.

One run: a total-field/scattered-field plane wave (gprMax's discrete plane wave, exact on the
grid for integer directions) polarised at 45 deg, so that it carries V and H alike, and the
near-to-far-field transform of the scattered field on a closed surface. Both objects are
symmetric in the plane of incidence, so nothing scatters across polarisations there and
each far-field component is its own polarisation's echo: sigma_V = 2 sigma |E_theta|^2 /
(|E_theta|^2 + |E_phi|^2), sigma_H likewise with E_phi (sigma gprMax's RCS of the whole).
Work files go to a temporary directory.
"""

import json
import os
import sys
import tempfile

import h5py
import numpy as np

import gprMax


def scene(d):
    dl = d["dl_m"]
    if d["object"] == "link":
        a, length = d["radius_m"], d["length_m"]
        half = [a + 6 * dl, a + 6 * dl, length / 2 + 6 * dl]
    else:
        half = [s / 2 + 5 * dl for s in d["size_m"]]
    pml = 10 * dl
    dom = [2 * (h + 6 * dl + pml) for h in half]
    c = [round(x / 2 / dl) * dl for x in dom]
    s = gprMax.Scene()
    s.add(gprMax.Title(name="twin full-wave RCS peer"))
    s.add(gprMax.Domain(p1=tuple(dom)))
    s.add(gprMax.Discretisation(p1=(dl,) * 3))
    s.add(gprMax.TimeWindow(time=d["time_window_s"]))
    s.add(gprMax.Waveform(wave_type="ricker", amp=1, freq=8e9, id="pulse"))
    if d["object"] == "link":
        lo = (c[0], c[1], c[2] - length / 2)
        hi = (c[0], c[1], c[2] + length / 2)
        s.add(gprMax.Cylinder(p1=lo, p2=hi, r=a, material_id="pec"))
    else:
        sz = d["size_m"]
        lo = tuple(ci - si / 2 for ci, si in zip(c, sz))
        hi = tuple(ci + si / 2 for ci, si in zip(c, sz))
        s.add(gprMax.Box(p1=lo, p2=hi, material_id="pec"))
    box_lo = tuple(ci - h for ci, h in zip(c, half))
    box_hi = tuple(ci + h for ci, h in zip(c, half))
    m = tuple(int(v) for v in d["m"])
    s.add(
        gprMax.DiscretePlaneWaveVector(
            p1=box_lo, p2=box_hi, m_vec=m, psi=45, waveform_id="pulse"
        )
    )
    s.add(
        gprMax.NTFFSurface(
            p1=tuple(x - 2 * dl for x in box_lo),
            p2=tuple(x + 2 * dl for x in box_hi),
            id="surface",
            origin=tuple(c),
        )
    )
    s.add(
        gprMax.NTFFFrequencyTransform(
            surface_id="surface",
            id="spectrum",
            frequencies=np.asarray(d["frequencies_hz"]),
            window="rectangular",
            save_surface_dft=False,
            plane_wave_index=0,
        )
    )
    b = -np.asarray(m, dtype=float)
    b /= np.linalg.norm(b)
    theta = float(np.degrees(np.arccos(b[2])))
    phi = float(np.degrees(np.arctan2(b[1], b[0])) % 360.0)
    s.add(
        gprMax.NTFFFarField(
            theta=(theta,),
            phi=(phi,),
            transform_id="spectrum",
            id="back",
            outputs=("Etheta", "Ephi", "rcs"),
        )
    )
    return s


def main():
    d = json.load(sys.stdin)
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "rcs")
        # gprMax reports progress on stdout: keep stdout for the JSON.
        saved = os.dup(1)
        os.dup2(2, 1)
        try:
            gprMax.run(scenes=[scene(d)], outputfile=out)
        finally:
            os.dup2(saved, 1)
        with h5py.File(out + ".h5", "r") as f:
            g = f["ntff/surface/frequency/spectrum/far_field/back/fields"]
            e_theta = np.abs(np.asarray(g["Etheta"][:, 0])) ** 2
            e_phi = np.abs(np.asarray(g["Ephi"][:, 0])) ** 2
            rcs = np.asarray(g["rcs"][:, 0], dtype=float)
            freq = np.asarray(f["ntff/surface/frequency/spectrum/frequencies"], dtype=float)
    total = e_theta + e_phi
    print(
        json.dumps(
            {
                "frequency_hz": freq.tolist(),
                "rcs_v_m2": (2 * rcs * e_theta / total).tolist(),
                "rcs_h_m2": (2 * rcs * e_phi / total).tolist(),
            }
        )
    )


if __name__ == "__main__":
    main()
