#!/usr/bin/env python3
"""Lab-like flexural curves made outside cemdem, for testing what the model can fit.

Pre-peak and post-peak follow the Popovics (1973) curve with the Thorenfeldt, Tomaszewicz and
Jensen (1987) post-peak factor k:

    sigma = f * n * x / (n - 1 + x**(n*k)),   x = eps / eps_p,   k = 1 before the peak,

with n = E / (E - f/eps_p) from the initial modulus E. A k well above 1 makes the branch
after the peak brittle. Each beam gets its own peak and strain at peak (a fixed, documented
spread, no random noise), as a stand-in for beam-to-beam scatter.

    python3 scripts/analytic_curves.py data/lab/analytic_brittle
"""
import os
import sys

E = 9.0e9          # initial modulus, Pa
F = 1.1e6          # peak flexural stress, Pa
EPS_P = 1.5e-4     # strain at peak
K_POST = 2.5       # post-peak factor (brittle)
END = 2.6e-4       # last strain
POINTS = 120
# (name, peak factor, strain-at-peak factor): the scatter of four beams.
BEAMS = [("beam_1", 1.00, 1.00), ("beam_2", 0.95, 0.97), ("beam_3", 1.06, 1.04), ("beam_4", 0.98, 1.02)]


def stress(eps, f, eps_p):
    n = E / (E - f / eps_p)
    x = eps / eps_p
    k = 1.0 if x <= 1.0 else K_POST
    return f * n * x / (n - 1.0 + x ** (n * k))


def main(out):
    os.makedirs(out, exist_ok=True)
    for name, pf, ef in BEAMS:
        f, ep = F * pf, EPS_P * ef
        path = os.path.join(out, name + ".csv")
        with open(path, "w") as fh:
            fh.write("# GENERATED, not measured and not made by cemdem: the Popovics (1973) curve with the\n")
            fh.write("# Thorenfeldt et al. (1987) post-peak factor, by scripts/analytic_curves.py:\n")
            fh.write(f"# E = {E:.3g} Pa, peak {f:.4g} Pa at strain {ep:.4g}, post-peak k = {K_POST}, no noise.\n")
            fh.write("flexural_strain,flexural_stress_mpa\n")
            for i in range(POINTS + 1):
                eps = END * i / POINTS
                fh.write(f"{eps:.6e},{stress(eps, f, ep) * 1e-6:.6e}\n")
        print("wrote", path)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "data/lab/analytic_brittle")
