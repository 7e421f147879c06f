"""A client of the live scope for the length of a run, for tools/bench/realtime.sh scope.

    scope_page.py browser URL SECONDS   the page in headless chromium; prints its update rate
    scope_page.py poll URL SECONDS      the page's requests from one keep-alive connection of this
                                        process (what the server costs, without a browser's)

Both wait up to 30 s for the scope to come up, and run at idle priority (SCHED_IDLE), as a client
would beside a loop that must come first (CREST_CLIENT_IDLE=0: normal priority).
"""
import http.client
import os
import sys
import time
import urllib.parse

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "browser"))
from webdriver import Browser  # noqa: E402

mode, url, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
idle = os.environ.get("CREST_CLIENT_IDLE", "1") == "1"
if idle:
    os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))


def wait_for_scope(conn_factory):
    deadline = time.time() + 30
    while True:
        try:
            c = conn_factory()
            c.request("GET", "/api/info")
            info = c.getresponse().read()
            return c, info
        except OSError:
            if time.time() > deadline:
                sys.exit("the scope at %s did not come up" % url)
            time.sleep(0.05)


u = urllib.parse.urlparse(url)
if mode == "poll":
    print("browser ready", flush=True)  # nothing to start
    conn, _ = wait_for_scope(lambda: http.client.HTTPConnection(u.hostname, u.port, timeout=5))
    start, n, size = time.time(), 0, 0
    paths = ["/api/signals?last=200&points=1500", "/api/status"]
    while time.time() - start < seconds * 0.8:
        t = time.time()
        for p in paths + (["/api/frequency", "/api/tune"] if n % 5 == 0 else []):
            conn.request("GET", p)
            size += len(conn.getresponse().read())
        n += 1
        time.sleep(max(0.0, 0.1 - (time.time() - t)))
    print("poll: %d rounds in %.1f s, %.1f per second, %.0f kB/s" %
          (n, time.time() - start, n / (time.time() - start), size / 1e3 / (time.time() - start)))
else:
    with Browser(idle=idle) as b:
        print("browser ready", flush=True)
        wait_for_scope(lambda: http.client.HTTPConnection(u.hostname, u.port, timeout=5))
        b.get(url)
        start, first = time.time(), b.js("return crestScope.updates")
        while time.time() - start < seconds * 0.8:
            time.sleep(0.5)
        n = b.js("return crestScope.updates") - first
        print("page: %d updates in %.1f s, %.1f per second (each: signals and status; frequency "
              "and tuning every 5th)" % (n, time.time() - start, n / (time.time() - start)))
