"""controller.json's linear_sos against scipy: scipy.signal.sosfilt(sos, e) is the controller's u,
sample for sample, in a closed-loop crest simulate run of the linear (p = 1) Table I controller.

    sos_crosscheck.py CREST SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
from scipy import signal

crest, source, work = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
deploy = os.path.join(source, "deploy")

text = open(os.path.join(deploy, "designs", "paper_table1.yaml")).read()
assert "p: 0.5 }" in text
open(os.path.join(work, "linear.yaml"), "w").write(text.replace("p: 0.5 }", "p: 1.0 }"))
subprocess.run([crest, "design", os.path.join(work, "linear.yaml"), "--out", os.path.join(work, "design")],
               check=True, stdout=subprocess.DEVNULL)
controller = json.load(open(os.path.join(work, "design", "controller.json")))
sos = np.array(controller["linear_sos"]["sos"])

open(os.path.join(work, "controller.yaml"), "w").write(
    "controller: { file: %s }\n"
    "reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }\n"
    "excitation_from_identifier: false\nloop_signals_block: 100\nallow_uncertified: false\n"
    % os.path.join(work, "design", "controller.json"))
local = open(os.path.join(deploy, "local.yaml")).read()
local = local.replace("params/reset_controller.yaml", os.path.join(work, "controller.yaml"))
local = local.replace(": params/", ": %s/params/" % deploy).replace("qos_dir: qos", "qos_dir: %s/qos" % deploy)
open(os.path.join(work, "deploy.yaml"), "w").write(local)
record = os.path.join(work, "loop.csv")
subprocess.run([crest, "simulate", os.path.join(work, "deploy.yaml"), "--duration-s", "0.3", "--record", record],
               check=True, stdout=subprocess.DEVNULL)

rec = np.genfromtxt(record, delimiter=",", names=True)
e, u = rec["e_m"], rec["u"]
filtered = signal.sosfilt(sos, e)
worst = np.max(np.abs(filtered - u))
scale = np.max(np.abs(u))
print("%d sections, %d samples: max |sosfilt(sos, e) - u| = %.3g, %.3g of max |u| = %.3g"
      % (len(sos), len(u), worst, worst / scale, scale))
if not (scale > 0 and worst <= 1e-9 * scale):
    sys.exit("sosfilt does not reproduce the controller's u")
