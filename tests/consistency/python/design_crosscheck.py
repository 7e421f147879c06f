#!/usr/bin/python3
"""Second opinion on `crest design`: the paper's design procedure (eqs. alpha, nu*, Oustaloup,
C0) written independently in numpy, compared with crest's JSON for the Table I config."""
import json, subprocess, sys
import numpy as np
from scipy.linalg import expm

crest, config = sys.argv[1], sys.argv[2]
tp = 2 * np.pi
wcg, wb, wh, wI, wF = tp * 100, tp * 12.5, tp * 800, tp * 8.33, tp * 1200
PM = np.radians(55); N = 4; p = gamma = 0.5

def G(w):  # eq. (plant) without delay
    return 0.5474 / (0.5718 * (1j * w) ** 2 + 0.95 * 1j * w + 146.3)

def plant_phase(w):
    return -np.arctan2(0.95 * w, 146.3 - 0.5718 * w * w)

def nu_of(phir):
    return (-np.pi + PM - plant_phase(wcg) + np.arctan(wcg / wF) + (np.pi / 2 - np.arctan(wcg / wI)) - phir) / \
        (np.arctan(wcg / wb) - np.arctan(wcg / wh))

def oustaloup(a):
    r = wh / wb; alpha = r ** (a / N); eta = r ** ((1 - a) / N)
    z, pl, wz = [], [], wb * np.sqrt(eta)
    for _ in range(N):
        z.append(wz); pl.append(wz * alpha); wz *= alpha * eta
    return np.array(z), np.array(pl)

def df_lag(w):
    A = np.diag([-wb, -wb]); B = np.array([[wb], [wb]]); C = np.array([[(1 - p) * (1 - wb / wh), p * (1 - wb / wh)]])
    Arho = np.diag([gamma, 1.0]); I = np.eye(2)
    E = expm(np.pi / w * A); Lam = w * w * I + A @ A
    Th = 2 * w * w / np.pi * (I + E) @ np.linalg.inv(I + Arho @ E) @ (I - Arho) @ np.linalg.inv(Lam)
    return (C @ np.linalg.solve(1j * w * I - A, (I + 1j * Th) @ B))[0, 0] + wb / wh

lin = lambda w: (1 + 1j * w / wh) / (1 + 1j * w / wb)
phir = np.angle(df_lag(wcg)) - np.angle(lin(wcg))
nu_star = nu_of(phir)
z, pl = oustaloup(nu_star + 1)
def cnr_unit(w):
    s = 1j * w
    return np.prod(1 + s / z) / np.prod(1 + s / pl) * (1 + wI / s) / (1 + s / wF)
C0 = 1 / abs(cnr_unit(wcg) * df_lag(wcg) * G(wcg))

eval_hz = [3.0, 30.0, 100.0, 700.0, 4000.0]
out = subprocess.run([crest, "design", config, "--json", "--eval-hz", ",".join(map(str, eval_hz))],
                     capture_output=True, text=True, check=True)
j = json.loads(out.stdout)
checks = [("nu_linear", j["nu_linear"], nu_of(0.0)), ("phase_lead_deg", j["phase_lead_deg"], np.degrees(phir)),
          ("nu", j["nu"], nu_star), ("c0", j["c0"], C0)]
for e in j["eval"]:
    w = tp * e["hz"]
    checks.append((f"nonreset at {e['hz']} Hz", complex(*e["nonreset"]), C0 * cnr_unit(w)))
    checks.append((f"reset DF at {e['hz']} Hz", complex(*e["reset_df"]), df_lag(w)))
failures = 0
for name, ours, ref in checks:
    err = abs(ours - ref) / max(abs(ref), 1e-300)
    flag = "" if err < 1e-9 else "  <-- MISMATCH"
    failures += bool(flag)
    print(f"{name:28s} crest {ours!s:40s} numpy {ref!s:40s} rel err {err:.1e}{flag}")
print("design cross-check:", "FAILED" if failures else "ok")
sys.exit(1 if failures else 0)
