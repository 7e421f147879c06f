"""The live scope in a real browser (Debian's headless chromium through chromedriver).

A lockstep run of deploy/local.yaml with crest launch --scope, and crest scope attached to the same
run from outside. The page is loaded and read: its charts hold the run's samples (every value
compared with the run's record), its status table lists all five components running, its
screenshot is not blank, and a tuning change made on the page is refused for an uncertified p and
applied at the sample the page shows for a certified one, as is a new reference (refused beyond
the travel); the record is then crest simulate --update's, byte for byte.

    scope_test.py CREST SOURCE_DIR WORK_DIR
"""
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from webdriver import Browser, png_pixels  # noqa: E402

CREST, SOURCE, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
DEPLOY = os.path.join(SOURCE, "deploy", "local.yaml")
DOMAIN = "173"
DURATION = "10"
FS = 20000.0
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def fetch(url, body=None, headers=None):
    req = urllib.request.Request(url, data=body, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def wait_for_url(log, proc, what):
    """The address the command printed, with its ?token=... when it tunes."""
    deadline = time.time() + 30
    while time.time() < deadline:
        m = re.search(r"(http://127\.0\.0\.1:\d+/(\?token=[0-9a-f]+)?)", open(log).read())
        if m:
            return m.group(1)
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    sys.exit("%s printed no address: %s" % (what, open(log).read()[-2000:]))


def read_record(path):
    with open(path) as f:
        return {int(row["k"]): row for row in csv.DictReader(f)}


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
run_dir = os.path.join(WORK, "run")
os.makedirs(run_dir)
record = os.path.join(WORK, "loop.csv")

with Browser(height=1900) as browser:
    # The run, with its scope on any free port.
    launch_log = os.path.join(WORK, "launch.err")
    # The run's secret id, given so that crest scope can join it below (a one-host run makes its
    # own otherwise, which no one else knows).
    run_env = dict(os.environ, CREST_RUN_ID="scope-browser-test-" + DOMAIN)
    launch = subprocess.Popen(
        [CREST, "launch", DEPLOY, "--domain", DOMAIN, "--duration-s", DURATION, "--record", record,
         "--run-dir", run_dir, "--scope", "127.0.0.1:0", "--tune", "--json"],
        stdout=subprocess.PIPE, stderr=open(launch_log, "w"), text=True, env=run_env)
    try:
        page = wait_for_url(launch_log, launch, "crest launch --scope --tune")
        check("?token=" in page, "the tuning address carries the run's token: %s" % page)
        url, token = page.split("?token=")[0], page.split("?token=")[-1]
        status, info = fetch(url + "api/info")
        check(status == 200 and info["mode"] == "lockstep", "/api/info answers: %s" % info)

        # Attacks on the server: another site's page (Host of its own), a change without the
        # run's token or with another (any local process can reach the port, issue 35 finding
        # 12), a malformed body, a value out of range. None is sent to the loop.
        status, body = fetch(url + "api/status", headers={"Host": "attacker.example:80"})
        check(status == 403, "a request with a foreign Host is refused (%d %s)" % (status, body))
        status, body = fetch(url + "api/tune", b'{"p": 0.3}', {"Content-Type": "application/json"})
        check(status == 403 and "X-Crest-Token" in body["error"],
              "a change without the run's token is refused (%d %s)" % (status, body))
        status, body = fetch(url + "api/tune", b'{"reference": {"kind": "constant", '
                             b'"position_m": 0.069}}',
                             {"Content-Type": "application/json", "X-Crest-Scope": "tune",
                              "X-Crest-Token": "0" * 32})
        check(status == 403 and "X-Crest-Token" in body["error"],
              "a reference of 69 mm with the old header and a guessed token is refused (%d %s)"
              % (status, body))
        tune = {"X-Crest-Token": token, "Content-Type": "application/json"}
        status, body = fetch(url + "api/tune", b'{"p": ', tune)
        check(status == 400 and "not a JSON object" in body["error"],
              "a malformed body is refused (%d %s)" % (status, body))
        status, body = fetch(url + "api/tune", b'{"p": 1.5}', tune)
        check(status == 409 and "p = 1.5 is outside [0, 1]" in body["reason"],
              "p = 1.5 is refused, naming the value (%d %s)" % (status, body))
        status, body = fetch(url + "api/tune", b'{"reference": {"kind": "constant", '
                             b'"position_m": 0.069}}', tune)
        check(status == 409 and "needs a drive of 18.44" in body["reason"]
              and "beyond the actuator's limit 10" in body["reason"],
              "69 mm with the run's token is refused: the drive it needs is beyond the limit "
              "(issue 35, finding 12) (%d %s)" % (status, body))
        status, body = fetch(url + "api/tune", b'{"p": "0.3"}', tune)
        check(status == 400 and "is not a number" in body["error"],
              "p given as a string is refused (%d %s)" % (status, body))
        status, body = fetch(url + "api/signals?last=-1")
        check(status == 400 and "last" in body["error"], "last = -1 is refused (%d %s)" % (status, body))

        # crest scope on the same run from outside: a reader of its domain and partition.
        attach_log = os.path.join(WORK, "scope.err")
        attach = subprocess.Popen(
            [CREST, "scope", DEPLOY, "--domain", DOMAIN, "--listen",
             "127.0.0.1:0", "--duration-s", "30"], stderr=open(attach_log, "w"), env=run_env)
        attached_url = wait_for_url(attach_log, attach, "crest scope")

        started = time.time()
        browser.get(page)
        browser.wait(lambda: browser.js(
            "return crestScope.updates > 5 && crestScope.last.signals && "
            "crestScope.last.signals.next_k > 2000"), what="the page's first samples")

        def change_on_page(field, value, button, what):
            """Types value into field and presses button: the page's answer once it has one."""
            browser.type(field, value)
            browser.click(button)
            return browser.wait(lambda: re.search(r"Refused.*|scheduled at sample (\d+)",
                                                  browser.text("#tune-result")), what=what)

        def applied_as_shown(field, value, button, what):
            """A change that is sent: the sample the page showed, once the controller applied it."""
            scheduled = change_on_page(field, value, button, what + ": its sample")
            shown = int(scheduled.group(1)) if scheduled.group(1) else -1
            applied = browser.wait(lambda: re.search(r"Applied at sample (\d+)",
                                                     browser.text("#tune-result")),
                                   timeout=60, what=what + ": the controller's answer")
            check(int(applied.group(1)) == shown,
                  "%s is applied at the sample the page showed (%d, applied at %s)" %
                  (what, shown, applied.group(1)))
            return shown

        # Tuning on the page: p = 0 is not certified (refused, nothing sent), p = 0.25 is.
        refused = change_on_page("#p", "0", "#apply", "the refusal of p = 0").group(0)
        check("nothing sent" in refused and "not certified" in refused,
              "p = 0 is refused on the page: %s" % refused)
        shown_k = applied_as_shown("#p", "0.25", "#apply", "p = 0.25")

        # The reference on the page: 2 m is beyond any stage's travel (refused, named, nothing
        # sent), a constant 2 um is applied at the sample shown.
        browser.click('#ref-kind option[value="constant"]')
        refused = change_on_page("#ref-value", "2", "#apply-reference",
                                 "the refusal of r = 2 m").group(0)
        check("nothing sent" in refused and "position_m = 2 must be within +-1 m" in refused,
              "a reference of 2 m is refused on the page: %s" % refused)
        reference_k = applied_as_shown("#ref-value", "2e-6", "#apply-reference", "r = 2 um")
        browser.wait(lambda: "position_m: 2e-06" in browser.text("#running-reference"),
                     what="the running reference shown")

        # The 10 ms window: 200 samples, fewer than the chart is wide, so every one is drawn.
        browser.click('#window option[value="0.01"]')
        browser.wait(lambda: browser.js("return crestScope.last.signals.k.length === 200"),
                     what="the 10 ms window")
        # The charts' own data, read back from Chart.js.
        page = browser.js("""
            const c = crestScope.charts, d = (n, i) => c[n].data.datasets[i].data;
            return {r: d('position', 0), y: d('position', 1), e: d('error', 0), u: d('effort', 0),
                    resets: d('effort', 1), every: crestScope.last.signals.every};""")
        check(page["every"] == 1 and len(page["y"]) == 200,
              "the 10 ms window holds every sample (%d points, every %d)" % (len(page["y"]), page["every"]))

        rows = browser.js("return [...document.querySelectorAll('#status tbody tr')].map("
                          "r => [r.dataset.component, r.children[1].textContent])")
        names = sorted(n for n, _ in rows)
        # (the identifier finishes once its plan is measured; the others run to the end)
        check(names == sorted(info["components"]) and all(s in ("running", "finished") for _, s in rows),
              "the status table lists all five components, running or finished: %s" % rows)

        png = browser.screenshot()
        open(os.path.join(WORK, "scope.png"), "wb").write(png)
        w, h, channels, pixels = png_pixels(png)
        colours = set()
        non_white = 0
        for line in pixels[::4]:
            for i in range(0, len(line), channels * 4):
                px = line[i:i + 3]
                colours.add(px)
                non_white += px != b"\xff\xff\xff"
        share = non_white / (len(pixels[::4]) * ((w + 3) // 4))
        check(share > 0.03 and len(colours) > 20,
              "the screenshot is not blank: %dx%d, %.1f %% not white, %d colours" %
              (w, h, 100 * share, len(colours)))

        # The identified lines on the page: the T points are the summary's lines, magnitude in dB
        # and phase unwrapped; a line of low coherence is drawn hollow, not dropped.
        lines = browser.wait(lambda: browser.js(
            "const f = crestScope.last.frequency; return f && f.hz.length >= 6 && f"),
            timeout=60, what="six identified lines on the page")
        drawn = browser.js("""
            const sets = crestScope.charts.magnitude.data.datasets;
            const t = sets.find(d => d.label === 'T measured');
            return {t: t.data, fill: t.pointBackgroundColor,
                    predicted: sets.filter(d => d.label.endsWith('predicted')).length};""")
        low = [c < 0.9 for c in lines["coherence"]]
        hollow = [f == "#fff" for f in drawn["fill"]]
        check(len(drawn["t"]) == len(lines["hz"]) and hollow == low,
              "every line is drawn, %d of low coherence hollow (coherence %s)" %
              (sum(low), [round(c, 3) for c in lines["coherence"]]))
        check(drawn["predicted"] == 3, "the prediction is drawn for S, T and L")
        # Beside them, the margins of the same prediction (the loop as it runs), as the server has
        # them (studies::PredictMargins, the numbers crest identify prints).
        margins = lines["prediction"]["margins"]
        shown = browser.js("return document.getElementById('predicted-margins').textContent")
        check(margins is not None and shown.startswith("Predicted (loop as run")
              and ("phase margin %.1f deg" % margins["phase_margin_deg"]) in shown,
              "the predicted margins of the loop as it runs are printed: %r" % shown)
        open(os.path.join(WORK, "scope-lines.png"), "wb").write(browser.screenshot())
        elapsed = time.time() - started
        updates = browser.js("return crestScope.updates")
        print("page updates: %d in %.1f s, %.1f per second" % (updates, elapsed, updates / elapsed))

        status, attached = fetch(attached_url + "api/status")
        heard = [c["name"] for c in attached["components"] if c["heard"]]
        check(sorted(heard) == names, "crest scope attached from outside hears all five: %s" % heard)
        status, body = fetch(attached_url + "api/tune", b'{"p": 0.3}', tune)
        check(status == 409 and "only reads" in body["error"],
              "crest scope, a reader, refuses to tune (%d %s)" % (status, body))
        status, attached_signals = fetch(attached_url + "api/signals?last=100")
        check(len(attached_signals["k"]) == 100, "crest scope attached from outside has the samples")

        out, _ = launch.communicate(timeout=120)
        summary = json.loads(out)
        check(launch.returncode == 0 and summary["ok"], "the run ends ok: %s" % summary.get("failure"))
        import cmath
        import math
        reported = sorted(summary["frequency_response"], key=lambda r: r["frequency_hz"])
        t_db = [20 * math.log10(abs(complex(*r["t"]))) for r in reported]
        page_db = [p["y"] for p in drawn["t"]]
        check(len(t_db) == len(page_db) and
              all(abs(a - b) <= 1e-12 * max(1, abs(a)) for a, b in zip(t_db, page_db)),
              "the page's |T| is the run's lines' (%s dB)" % [round(v, 2) for v in page_db])
        phases = [cmath.phase(complex(*r["l"])) for r in reported]
        unwrapped = [phases[0]]
        for ph in phases[1:]:
            unwrapped.append(unwrapped[-1] + math.remainder(ph - unwrapped[-1], 2 * math.pi))
        page_phase = lines["functions"]["l"]["phase_deg"]
        check(all(abs(math.degrees(a) - b) < 1e-9 for a, b in zip(unwrapped, page_phase)),
              "the phase of L is unwrapped (%s deg)" % [round(v, 1) for v in page_phase])
        answers = [(a["accepted"], a["applied_at_k"]) for a in summary["config_status"]]
        check(answers == [(True, shown_k), (True, reference_k)],
              "the controller answered only the two changes sent: %s" % answers)
        attach.terminate()
        attach.wait(10)
    finally:
        if launch.poll() is None:
            launch.kill()

# Every value the charts held is the record's, exactly.
rec = read_record(record)
mismatch = 0
for name, column in (("r", "r_m"), ("y", "y_m"), ("e", "e_m"), ("u", "u")):
    for point in page[name]:
        k = round(point["x"] * FS)
        mismatch += float(rec[k][column]) != point["y"]
resets = {k for k, row in rec.items() if row["reset"] == "1"}
page_resets = {round(p["x"] * FS) for p in page["resets"]}
window = {round(p["x"] * FS) for p in page["y"]}
check(mismatch == 0, "the charts' %d values are the record's exactly (%d differ)" %
      (4 * len(page["y"]), mismatch))
check(page_resets == resets & window and page_resets,
      "the marked resets are the record's in the window (%d)" % len(page_resets))

# The run with the page's change is crest simulate's with the same update, byte for byte.
sim = os.path.join(WORK, "sim.csv")
subprocess.run([CREST, "simulate", DEPLOY, "--duration-s", DURATION, "--update",
                "%d:p=0.25" % shown_k, "--update", "%d:r=2e-6" % reference_k, "--record", sim],
               check=True, stdout=subprocess.DEVNULL)
check(open(sim, "rb").read() == open(record, "rb").read(),
      "the record is crest simulate --update %d:p=0.25 --update %d:r=2e-6's, byte for byte" %
      (shown_k, reference_k))
rec_r = [float(rec[k]["r_m"]) for k in (reference_k - 1, reference_k)]
check(rec_r[1] == 2e-6 and rec_r[0] != 2e-6,
      "the record's r becomes 2 um at sample %d exactly (%g before)" % (reference_k, rec_r[0]))

if failures:
    sys.exit("%d check(s) failed" % len(failures))
