#!/usr/bin/python3
"""Second opinion on `crest df`: the paper's eqs. (DF) and (thetad) implemented literally with
scipy (Guo's Gamma_D = Delta_D^-1 A_rho Delta Lambda^-1), on random stable reset systems, and the
first harmonic of a fine-step scipy ODE simulation of one of them."""
import json, subprocess, sys, tempfile, os
import numpy as np
from scipy.linalg import expm
from scipy.integrate import solve_ivp

crest = sys.argv[1]
rng = np.random.default_rng(3)

def theta_literal(A, Arho, w):
    n = A.shape[0]; I = np.eye(n)
    E = expm(np.pi / w * A)
    Lam = w * w * I + A @ A
    Dl = I + E
    DlD = I + Arho @ E
    Gam = np.linalg.inv(DlD) @ Arho @ Dl @ np.linalg.inv(Lam)
    return -2 * w * w / np.pi * Dl @ (Gam - np.linalg.inv(Lam))

def df_literal(A, B, C, D, Arho, w):
    n = A.shape[0]
    Th = theta_literal(A, Arho, w)
    return (C @ np.linalg.solve(1j * w * np.eye(n) - A, (np.eye(n) + 1j * Th) @ B) + D)[0, 0]

def fmt(M):
    return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in M) + "]"

failures = 0
with tempfile.TemporaryDirectory() as tmp:
    for trial in range(12):
        n = 1 + trial % 3
        M = rng.uniform(-1, 1, (n, n)); S = rng.uniform(-1, 1, (n, n))
        A = -40 * (M @ M.T + 0.5 * np.eye(n)) + 25 * (S - S.T)
        B = rng.uniform(-1, 1, (n, 1)); C = rng.uniform(-1, 1, (1, n)); D = rng.uniform(-1, 1, (1, 1))
        Arho = 0.4 * rng.uniform(-1, 1, (n, n))
        path = os.path.join(tmp, f"e{trial}.yaml")
        with open(path, "w") as f:
            f.write(f"A: {fmt(A)}\nB: {fmt(B)}\nC: {fmt(C)}\nD: {fmt(D)}\nreset_matrix: {fmt(Arho)}\n")
        freqs = [0.7, 6.0, 45.0, 400.0]
        out = subprocess.run([crest, "df", path, "--eval-hz", ",".join(map(str, freqs)), "--json"],
                             capture_output=True, text=True, check=True)
        for point in json.loads(out.stdout)["points"]:
            w = 2 * np.pi * point["hz"]
            ours = complex(*point["df"])
            ref = df_literal(A, B, C, D, Arho, w)
            err = abs(ours - ref) / max(abs(ref), 1e-12)
            if err > 1e-9:
                failures += 1
                print(f"trial {trial} at {point['hz']} Hz: crest {ours} literal {ref} (rel err {err:.2e})")

    # A time-domain opinion from an adaptive ODE solver with exact reset instants: the lag element of
    # Table I, gamma = 0.5, p = 0.5 (Sigma*_r), at 100 Hz.
    wb, wh = 2 * np.pi * 12.5, 2 * np.pi * 800
    p, gamma, w = 0.5, 0.5, 2 * np.pi * 100
    A = np.array([[-wb, 0], [0, -wb]]); B = np.array([wb, wb]); Cv = np.array([(1 - p) * (1 - wb / wh), p * (1 - wb / wh)])
    D = wb / wh
    # Each half period is smooth: integrate y e^{-jwt} over it with Simpson's rule using the dense
    # output, both ends included (the jump at a reset lies between half periods, not inside one).
    from scipy.integrate import simpson
    x = np.zeros(2); T = 2 * np.pi / w; half = T / 2; acc = 0j; span = 0.0
    for k in range(2 * 60):
        sol = solve_ivp(lambda t, x: A @ x + B * np.sin(w * t), (k * half, (k + 1) * half), x,
                        method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
        if k >= 2 * 50:
            tt = np.linspace(k * half, (k + 1) * half, 4001)
            y = Cv @ sol.sol(tt) + D * np.sin(w * tt)
            acc += simpson(y * np.exp(-1j * w * tt), x=tt); span += half
        x = sol.y[:, -1].copy(); x[0] *= gamma
    h1 = 2j * acc / span
    path = os.path.join(tmp, "lag.yaml")
    with open(path, "w") as f:
        f.write(f"A: [[{-wb!r}]]\nB: [[{wb!r}]]\nC: [[{1 - wb / wh!r}]]\nD: [[{wb / wh!r}]]\ngamma: 0.5\np: 0.5\n")
    out = subprocess.run([crest, "df", path, "--eval-hz", "100", "--json"], capture_output=True, text=True, check=True)
    ours = complex(*json.loads(out.stdout)["points"][0]["df"])
    err = abs(ours - h1) / abs(h1)
    print(f"lag element at 100 Hz: crest DF {ours:.8f}, ODE first harmonic {h1:.8f}, rel err {err:.2e}")
    if err > 1e-7:
        failures += 1

print("describing function cross-check:", "FAILED" if failures else "ok")
sys.exit(1 if failures else 0)
