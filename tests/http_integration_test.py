#!/usr/bin/env python3
"""Integration tests of `vigil serve`: each test starts the real server on a free port (--port 0,
the port read from its log), talks HTTP/1.1 to it over loopback with http.client (and raw sockets
where http.client cannot say what is needed: Expect: 100-continue, slow clients, broken HTTP), and
validates the responses against the schemas of openapi.yaml. Each server is stopped with SIGTERM
and must exit 0.

    python3 tests/http_integration_test.py --binary build/vigil [-v] [unittest args...]

Needs PyYAML and jsonschema (Debian: python3-yaml, python3-jsonschema).
"""

import argparse
import datetime as dt
import http.client
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import unittest

import jsonschema
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BINARY = None  # set from --binary
OPENAPI_PATH = os.path.join(ROOT, "openapi.yaml")
with open(OPENAPI_PATH, "rb") as f:
    OPENAPI_BYTES = f.read()
SPEC = yaml.safe_load(OPENAPI_BYTES)

ISO_UTC = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(Z|[+-]\d\d:\d\d)$")
PLAN_ID = re.compile(r"^[0-9a-f]{32}$")


def validator(schema_name):
    """A validator for components/schemas/<schema_name>, resolving $refs inside openapi.yaml."""
    schema = {"$ref": "#/components/schemas/" + schema_name, "components": SPEC["components"]}
    return jsonschema.Draft202012Validator(schema)


VALIDATORS = {}


def check_schema(test, document, schema_name):
    v = VALIDATORS.setdefault(schema_name, validator(schema_name))
    errors = sorted(v.iter_errors(document), key=lambda e: list(e.path))
    if errors:
        e = errors[0]
        test.fail("response does not match %s at %s: %s" % (schema_name, "/".join(map(str, e.path)), e.message))


# ---- requests ---------------------------------------------------------------------------------

TZ = dt.timezone(dt.timedelta(hours=1))


def plan_request(days=2, workers=1, nights=1):
    """A roster: `workers` workers, each with `nights` night shifts 23:00-07:00, over `days` days."""
    start = dt.datetime(2026, 3, 2, 8, 0, tzinfo=TZ)
    end = start + dt.timedelta(days=days)
    ws = []
    for w in range(workers):
        shifts = []
        for d in range(nights):
            s = start.replace(hour=23) + dt.timedelta(days=d)
            shifts.append({"start": s.isoformat(), "end": (s + dt.timedelta(hours=8)).isoformat()})
        ws.append({"id": "w%d" % w, "shifts": shifts})
    return {"horizon": {"start": start.isoformat(), "end": end.isoformat()}, "workers": ws}


SMALL_PLAN = plan_request(days=2, workers=1, nights=1)  # ~0.2 s
# Seconds of optimisation on one CPU thread: long enough to be caught queued or running.
BIG_PLAN = plan_request(days=28, workers=12, nights=27)
SIMULATION = {
    "start": "2026-03-02T12:00:00+01:00",
    "end": "2026-03-04T12:00:00+01:00",
    "shifts": [{"start": "2026-03-02T23:00:00+01:00", "end": "2026-03-03T07:00:00+01:00"}],
}


class Response:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers  # http.client.HTTPMessage (case-insensitive)
        self.body = body

    def json(self):
        return json.loads(self.body.decode("utf-8"))

    def header(self, name):
        return self.headers.get(name)


class Server:
    """`vigil serve --port 0 ARGS` with its log collected; stop() sends SIGTERM. Without --data-dir
    in ARGS the server keeps its plans in memory (--memory), so that every test starts empty."""

    def __init__(self, *args, env=None):
        if "--data-dir" not in args and "--memory" not in args:
            args = ("--memory", *args)
        self.args = [BINARY, "serve", "--port", "0", *args]
        self.proc = subprocess.Popen(self.args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, errors="replace", env=env)
        self.lines = []
        self.lines_lock = threading.Lock()
        self.port = None
        ready = threading.Event()

        def pump():
            for line in self.proc.stderr:
                with self.lines_lock:
                    self.lines.append(line.rstrip("\n"))
                m = re.search(r"listening on http://127\.0\.0\.1:(\d+)", line)
                if m and self.port is None:
                    self.port = int(m.group(1))
                    ready.set()
            ready.set()

        self.reader = threading.Thread(target=pump, daemon=True)
        self.reader.start()
        if not ready.wait(15) or self.port is None:
            self.proc.kill()
            raise RuntimeError("vigil serve did not report its port; log:\n" + "\n".join(self.lines))

    def log(self):
        with self.lines_lock:
            return list(self.lines)

    def connection(self, timeout=30):
        return http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)

    def request(self, method, path, body=None, headers=None, conn=None, timeout=30):
        headers = dict(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            headers.setdefault("Content-Type", "application/json")
        own = conn is None
        conn = conn or self.connection(timeout)
        try:
            conn.request(method, path, body=body, headers=headers)
            r = conn.getresponse()
            return Response(r.status, r.headers, r.read())
        finally:
            if own:
                conn.close()

    def raw(self, data, timeout=5, read_until_close=True):
        """Sends raw bytes; returns everything read until the server closes (or the timeout)."""
        with socket.create_connection(("127.0.0.1", self.port), timeout=timeout) as s:
            s.sendall(data)
            out = b""
            try:
                while True:
                    chunk = s.recv(65536)
                    if not chunk:
                        break
                    out += chunk
                    if not read_until_close and b"\r\n\r\n" in out:
                        break
            except socket.timeout:
                pass
            return out

    def stop(self, timeout=10):
        """SIGTERM; returns (exit code, seconds taken)."""
        if self.proc.poll() is not None:
            self.reader.join(5)
            self.proc.stderr.close()
            return self.proc.returncode, 0.0
        t0 = time.monotonic()
        self.proc.send_signal(signal.SIGTERM)
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            code = None
        self.reader.join(5)
        self.proc.stderr.close()
        return code, time.monotonic() - t0


class ServerTest(unittest.TestCase):
    server_args = ()

    def setUp(self):
        self.server = Server(*self.server_args)

    def tearDown(self):
        # Cancel whatever is still running so that the server stops quickly.
        code, seconds = self.server.stop()
        if code != 0:
            print("\n".join(self.server.log()[-30:]), file=sys.stderr)
        self.assertEqual(code, 0, "vigil serve must exit 0 on SIGTERM")

    # helpers
    def post_plan(self, plan, expect=202):
        r = self.server.request("POST", "/v1/plans", plan)
        self.assertEqual(r.status, expect, r.body)
        return r

    def submit(self, plan):
        r = self.post_plan(plan)
        doc = r.json()
        check_schema(self, doc, "PlanCreated")
        return doc["id"]

    def status(self, plan_id, query=""):
        r = self.server.request("GET", "/v1/plans/" + plan_id + query)
        self.assertEqual(r.status, 200, r.body)
        doc = r.json()
        check_schema(self, doc, "PlanStatus")
        return r, doc

    def wait_for(self, plan_id, statuses, timeout=30):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            _, doc = self.status(plan_id, "?wait=1")
            if doc["status"] in statuses:
                return doc
        self.fail("plan %s did not reach %s in %s s" % (plan_id, statuses, timeout))

    def assert_problem(self, r, status, pointer=None, parameter=None):
        self.assertEqual(r.status, status, r.body)
        self.assertEqual(r.header("Content-Type"), "application/problem+json")
        doc = r.json()
        check_schema(self, doc, "Problem")
        self.assertEqual(doc["status"], status)
        for key in ("type", "title", "detail", "errors"):
            self.assertIn(key, doc)
        if pointer is not None:
            self.assertIn(pointer, [e["pointer"] for e in doc["errors"]], doc)
        if parameter is not None:
            self.assertIn(parameter, [e.get("parameter") for e in doc["errors"]], doc)
        self.assertTrue(r.header("X-Request-Id"))
        return doc


# ---- the tests --------------------------------------------------------------------------------


class OperationsTest(ServerTest):
    def test_healthz_readyz(self):
        r = self.server.request("GET", "/healthz")
        self.assertEqual(r.status, 200)
        self.assertEqual(r.header("Content-Type"), "application/json")
        check_schema(self, r.json(), "Health")
        self.assertEqual(r.json(), {"status": "ok"})
        r = self.server.request("GET", "/readyz")
        self.assertEqual(r.status, 200)
        self.assertEqual(r.json(), {"status": "ready"})

    def test_openapi_is_the_repository_document(self):
        r = self.server.request("GET", "/openapi.yaml")
        self.assertEqual(r.status, 200)
        self.assertEqual(r.header("Content-Type"), "application/yaml")
        self.assertEqual(r.body, OPENAPI_BYTES)

    def test_metrics(self):
        self.server.request("GET", "/healthz")
        self.server.request("GET", "/nowhere")
        plan_id = self.submit(SMALL_PLAN)
        self.wait_for(plan_id, {"succeeded"})
        r = self.server.request("GET", "/metrics")
        self.assertEqual(r.status, 200)
        self.assertTrue(r.header("Content-Type").startswith("text/plain; version=0.0.4"))
        text = r.body.decode()
        for line in [
            'vigil_http_requests_total{route="/healthz",method="GET",code="200"} 1',
            'vigil_http_requests_total{route="unmatched",method="GET",code="404"} 1',
            'vigil_http_requests_total{route="/v1/plans",method="POST",code="202"} 1',
            'vigil_plans_finished_total{outcome="succeeded"} 1',
            'vigil_plans_finished_total{outcome="failed"} 0',
            "vigil_plan_queue_depth 0",
            "vigil_plans_running 0",
        ]:
            self.assertIn(line, text)
        self.assertRegex(text, r'vigil_http_request_duration_seconds_bucket\{route="/healthz",le="\+Inf"\} 1\n')
        self.assertRegex(text, r'vigil_http_request_duration_seconds_count\{route="/v1/plans/\{id\}"\} \d+')
        self.assertRegex(text, r"# TYPE vigil_http_request_duration_seconds histogram")
        self.assertRegex(text, r"vigil_http_connections \d+")
        m = re.search(r"^vigil_optimiser_seconds_total (\S+)$", text, re.M)
        self.assertTrue(m and float(m.group(1)) > 0, text)
        # Every sample line is "name{labels} value" or "name value".
        for line in text.splitlines():
            if line and not line.startswith("#"):
                self.assertRegex(line, r'^[a-z_]+(\{[a-z_]+="[^"]*"(,[a-z_]+="[^"]*")*\})? [0-9.e+-]+$')

    def test_request_id_and_log_line(self):
        r = self.server.request("GET", "/healthz", headers={"X-Request-Id": "client-42.a:b"})
        self.assertEqual(r.header("X-Request-Id"), "client-42.a:b")
        r = self.server.request("GET", "/healthz", headers={"X-Request-Id": "bad id<script>" + "x" * 300})
        rid = r.header("X-Request-Id")
        self.assertTrue(rid.startswith("badidscript"))
        self.assertEqual(len(rid), 128)
        r = self.server.request("GET", "/healthz")
        self.assertRegex(r.header("X-Request-Id"), r"^[0-9a-f]{32}$")
        r = self.server.request("GET", "/v1/plans/nope", headers={"X-Request-Id": "err-1"})
        self.assertEqual(r.status, 404)
        self.assertEqual(r.header("X-Request-Id"), "err-1")
        time.sleep(0.2)
        log = "\n".join(self.server.log())
        self.assertRegex(log, r"request_id=client-42\.a:b method=GET path=/healthz status=200 duration_ms=\d+\.\d+")
        self.assertRegex(log, r"request_id=err-1 method=GET path=/v1/plans/nope status=404 duration_ms=")

    def test_keep_alive(self):
        conn = self.server.connection()
        try:
            for _ in range(3):
                r = self.server.request("GET", "/healthz", conn=conn)
                self.assertEqual(r.status, 200)
            r = self.server.request("POST", "/v1/simulations", SIMULATION, conn=conn)
            self.assertEqual(r.status, 200)
            r = self.server.request("GET", "/nothing", conn=conn)  # an error keeps the connection
            self.assertEqual(r.status, 404)
            r = self.server.request("GET", "/healthz", conn=conn)
            self.assertEqual(r.status, 200)
        finally:
            conn.close()
        time.sleep(0.2)
        self.assertIn("vigil_http_connections 1\n", self.server.request("GET", "/metrics").body.decode())


class SimulationTest(ServerTest):
    def test_simulation(self):
        r = self.server.request("POST", "/v1/simulations", SIMULATION)
        self.assertEqual(r.status, 200, r.body)
        self.assertEqual(r.header("Content-Type"), "application/json")
        doc = r.json()
        check_schema(self, doc, "SimulationResult")
        self.assertEqual(doc["model"], "hybrid_pr")
        self.assertEqual(len(doc["trace"]["alertness"]), 48 * 6 + 1)

    def test_simulation_errors(self):
        r = self.server.request("POST", "/v1/simulations", b'{"start": ', {"Content-Type": "application/json"})
        self.assert_problem(r, 400, pointer="")
        bad = dict(SIMULATION, end="2026-03-01T12:00:00+01:00")
        self.assert_problem(self.server.request("POST", "/v1/simulations", bad), 422, pointer="/end")
        bad = dict(SIMULATION, tau_hours="long")
        self.assert_problem(self.server.request("POST", "/v1/simulations", bad), 422, pointer="/tau_hours")
        body = json.dumps(SIMULATION).encode()
        # 415: no content type, another type, another charset; UTF-8 with a parameter is fine.
        self.assert_problem(self.server.request("POST", "/v1/simulations", body), 415)
        r = self.server.request("POST", "/v1/simulations", body, {"Content-Type": "text/plain"})
        self.assert_problem(r, 415)
        r = self.server.request("POST", "/v1/simulations", body, {"Content-Type": "application/json; charset=latin1"})
        self.assert_problem(r, 415)
        r = self.server.request("POST", "/v1/simulations", body, {"Content-Type": "Application/JSON; charset=UTF-8"})
        self.assertEqual(r.status, 200)

    def test_not_found_and_method_not_allowed(self):
        for path in ["/", "/v1", "/v1/plan", "/v1/plans/", "/v1/plans/abc/other", "/healthz/x", "/v2/plans"]:
            self.assert_problem(self.server.request("GET", path), 404)
        for method, path, allow in [
            ("PUT", "/v1/plans", "GET, POST"),
            ("GET", "/v1/simulations", "POST"),
            ("DELETE", "/v1/simulations", "POST"),
            ("POST", "/healthz", "GET"),
            ("PATCH", "/v1/plans/0123456789abcdef0123456789abcdef", "GET, DELETE"),
            ("POST", "/v1/plans/0123456789abcdef0123456789abcdef/result", "GET"),
            ("DELETE", "/v1/plans/0123456789abcdef0123456789abcdef/events", "GET"),
            ("POST", "/metrics", "GET"),
        ]:
            r = self.server.request(method, path, b"{}" if method in ("POST", "PUT", "PATCH") else None,
                                    {"Content-Type": "application/json"})
            self.assert_problem(r, 405)
            self.assertEqual(r.header("Allow"), allow)

    def test_body_limit(self):
        big = b'{"start": "' + b"x" * (1024 * 1024 + 10) + b'"}'
        r = self.server.request("POST", "/v1/simulations", big, {"Content-Type": "application/json"})
        self.assert_problem(r, 413)
        # A chunked body over the limit, too.
        conn = self.server.connection()
        try:
            conn.putrequest("POST", "/v1/plans")
            conn.putheader("Content-Type", "application/json")
            conn.putheader("Transfer-Encoding", "chunked")
            conn.endheaders()
            try:
                for _ in range(20):
                    piece = b" " * 65536
                    conn.send(b"%x\r\n%s\r\n" % (len(piece), piece))
                conn.send(b"0\r\n\r\n")
            except (BrokenPipeError, ConnectionResetError):
                pass
            r = conn.getresponse()
            self.assertEqual(r.status, 413)
            self.assertEqual(r.getheader("Connection"), "close")
            r.read()
        finally:
            conn.close()
        self.assertEqual(self.server.request("GET", "/healthz").status, 200)

    def test_header_limit_and_broken_http(self):
        out = self.server.raw(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 20000 + b"\r\n\r\n")
        self.assertTrue(out.startswith(b"HTTP/1.1 431 "), out[:200])
        self.assertIn(b"application/problem+json", out)
        out = self.server.raw(b"THIS IS NOT HTTP\r\n\r\n")
        self.assertTrue(out.startswith(b"HTTP/1.1 400 "), out[:200])
        body = out.split(b"\r\n\r\n", 1)[1]
        check_schema(self, json.loads(body), "Problem")
        self.assertEqual(self.server.request("GET", "/healthz").status, 200)


class ExpectContinueTest(ServerTest):
    def expect(self, path, body, content_type="application/json", length=None):
        head = ("POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: %s\r\nContent-Length: %d\r\n"
                "Expect: 100-continue\r\n\r\n" % (path, content_type, len(body) if length is None else length))
        s = socket.create_connection(("127.0.0.1", self.server.port), timeout=10)
        s.sendall(head.encode())
        first = s.recv(65536)
        return s, first

    def test_expect_100_continue(self):
        body = json.dumps(SIMULATION).encode()
        s, first = self.expect("/v1/simulations", body)
        with s:
            self.assertTrue(first.startswith(b"HTTP/1.1 100 Continue\r\n"), first)
            s.sendall(body)
            out = b""
            while b"\r\n\r\n" not in out:
                out += s.recv(65536)
            self.assertTrue(out.startswith(b"HTTP/1.1 200 OK"), out[:200])

    def test_expect_refused_without_body(self):
        s, first = self.expect("/v1/simulations", b"", length=50 * 1024 * 1024)
        with s:
            self.assertTrue(first.startswith(b"HTTP/1.1 413 "), first)
        s, first = self.expect("/v1/simulations", b"{}", content_type="text/csv")
        with s:
            self.assertTrue(first.startswith(b"HTTP/1.1 415 "), first)
        s, first = self.expect("/v1/elsewhere", b"{}")
        with s:
            self.assertTrue(first.startswith(b"HTTP/1.1 404 "), first)


class SlowClientTest(ServerTest):
    server_args = ("--request-timeout", "0.5")

    def test_slow_client_is_dropped(self):
        s = socket.create_connection(("127.0.0.1", self.server.port), timeout=5)
        with s:
            t0 = time.monotonic()
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")  # ... and never the end of the header
            # Meanwhile other clients are served.
            self.assertEqual(self.server.request("GET", "/healthz").status, 200)
            data = s.recv(1024)  # the server closes: b"" (or a reset)
            elapsed = time.monotonic() - t0
            self.assertEqual(data, b"")
            self.assertGreater(elapsed, 0.3)
            self.assertLess(elapsed, 3.0)
        # A body that trickles in too slowly is dropped as well.
        s = socket.create_connection(("127.0.0.1", self.server.port), timeout=5)
        with s:
            s.sendall(b"POST /v1/simulations HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      b"Content-Length: 100\r\n\r\n{")
            t0 = time.monotonic()
            try:
                for _ in range(10):
                    time.sleep(0.2)
                    s.sendall(b" ")
            except (BrokenPipeError, ConnectionResetError):
                pass
            try:
                data = s.recv(1024)
            except ConnectionResetError:
                data = b""
            self.assertEqual(data, b"")
            self.assertLess(time.monotonic() - t0, 3.0)
        time.sleep(0.1)
        self.assertIn("dropped connection", "\n".join(self.server.log()))


class PlanLifecycleTest(ServerTest):
    def test_submit_poll_result(self):
        r = self.post_plan(SMALL_PLAN)
        doc = r.json()
        check_schema(self, doc, "PlanCreated")
        self.assertRegex(doc["id"], PLAN_ID)
        self.assertIn(doc["status"], ("queued", "running"))
        self.assertRegex(doc["created_at"], ISO_UTC)
        self.assertEqual(r.header("Location"), "/v1/plans/" + doc["id"])
        r, status = self.status(doc["id"])
        if status["status"] in ("queued", "running"):
            self.assertEqual(r.header("Retry-After"), "1")
        final = self.wait_for(doc["id"], {"succeeded", "failed"})
        self.assertEqual(final["status"], "succeeded", final)
        self.assertEqual(final["progress"]["workers_done"], 1)
        self.assertEqual(final["progress"]["workers_total"], 1)
        self.assertEqual(final["progress"]["workers"][0]["id"], "w0")
        self.assertGreater(final["progress"]["workers"][0]["iteration"], 0)
        for key in ("created_at", "started_at", "finished_at"):
            self.assertRegex(final[key], ISO_UTC)
        r, _ = self.status(doc["id"])
        self.assertIsNone(r.header("Retry-After"))
        r = self.server.request("GET", r.header("Location") or "/v1/plans/%s/result" % doc["id"])
        r = self.server.request("GET", "/v1/plans/%s/result" % doc["id"])
        self.assertEqual(r.status, 200, r.body)
        result = r.json()
        check_schema(self, result, "PlanResult")
        self.assertEqual(result["workers"][0]["id"], "w0")
        self.assertEqual(result["window"], SMALL_PLAN["horizon"])
        # Finished: cancelling is a conflict.
        self.assert_problem(self.server.request("DELETE", "/v1/plans/" + doc["id"]), 409)
        _, after = self.status(doc["id"])
        self.assertEqual(after["status"], "succeeded")

    def test_invalid_plans(self):
        bad = json.loads(json.dumps(SMALL_PLAN))
        bad["workers"][0]["shifts"][0]["end"] = "2026-03-02T22:00:00+01:00"
        self.assert_problem(self.post_plan(bad, 422), 422, pointer="/workers/0/shifts/0/end")
        bad = json.loads(json.dumps(SMALL_PLAN))
        bad["workers"] = [dict(bad["workers"][0], id="w%d" % i) for i in range(51)]
        self.assert_problem(self.post_plan(bad, 422), 422, pointer="/workers")
        bad = json.loads(json.dumps(SMALL_PLAN))
        bad["workers"][0]["shifts"] = bad["workers"][0]["shifts"] * 201
        self.assert_problem(self.post_plan(bad, 422), 422, pointer="/workers/0/shifts")
        bad = json.loads(json.dumps(SMALL_PLAN))
        bad["horizon"]["end"] = "2026-06-02T08:00:00+01:00"
        self.assert_problem(self.post_plan(bad, 422), 422, pointer="/horizon/end")
        r = self.server.request("POST", "/v1/plans", b"[1, 2", {"Content-Type": "application/json"})
        self.assert_problem(r, 400)
        r = self.server.request("POST", "/v1/plans", b"", {"Content-Type": "application/json"})
        self.assert_problem(r, 400)
        r = self.server.request("POST", "/v1/plans", json.dumps(SMALL_PLAN).encode(), {"Content-Type": "text/json"})
        self.assert_problem(r, 415)
        r = self.server.request("GET", "/v1/plans?limit=5")
        self.assertEqual(r.json()["items"], [])

    def test_unknown_plan(self):
        for method, path in [("GET", ""), ("DELETE", ""), ("GET", "/result"), ("GET", "/events"), ("GET", "?wait=1")]:
            for plan_id in ["0123456789abcdef0123456789abcdef", "..", "%2e%2e", "a" * 300]:
                p = "/v1/plans/" + plan_id
                if "?" in path:
                    p += path
                else:
                    p += path
                self.assert_problem(self.server.request(method, p), 404)

    def test_cancel_running_and_queued(self):
        running = self.submit(BIG_PLAN)
        queued = self.submit(BIG_PLAN)
        self.wait_for(running, {"running"})
        _, q = self.status(queued)
        self.assertEqual(q["status"], "queued")
        self.assertIsNone(q["started_at"])
        # A plan that has not succeeded has no result yet: 409 with Retry-After.
        r = self.server.request("GET", "/v1/plans/%s/result" % running)
        self.assert_problem(r, 409)
        self.assertEqual(r.header("Retry-After"), "1")
        # Cancel the queued one, then the running one (stops within 200 ms).
        r = self.server.request("DELETE", "/v1/plans/" + queued)
        self.assertEqual(r.status, 200, r.body)
        check_schema(self, r.json(), "PlanStatus")
        self.assertEqual(r.json()["status"], "cancelled")
        t0 = time.monotonic()
        r = self.server.request("DELETE", "/v1/plans/" + running)
        self.assertEqual(r.status, 200, r.body)
        doc = r.json()
        check_schema(self, doc, "PlanStatus")
        # The service waits up to 200 ms for the optimisers to stop; on a loaded machine the
        # record may still say running then, and says cancelled very soon after.
        self.assertIn(doc["status"], ("cancelled", "running"))
        after = self.wait_for(running, {"cancelled"}, timeout=5)
        self.assertLess(time.monotonic() - t0, 2.0)
        self.assertRegex(after["finished_at"], ISO_UTC)
        # Cancelled: no result, and a second DELETE is a conflict.
        self.assert_problem(self.server.request("GET", "/v1/plans/%s/result" % running), 409)
        self.assert_problem(self.server.request("DELETE", "/v1/plans/" + running), 409)


class ListTest(ServerTest):
    server_args = ("--workers", "2")

    def test_list_filter_limit_cursor(self):
        ids = [self.submit(SMALL_PLAN) for _ in range(3)]
        for i in ids:
            self.wait_for(i, {"succeeded"})
        cancelled = self.submit(BIG_PLAN)
        self.assertEqual(self.server.request("DELETE", "/v1/plans/" + cancelled).status, 200)
        self.wait_for(cancelled, {"cancelled"}, timeout=5)

        r = self.server.request("GET", "/v1/plans")
        self.assertEqual(r.status, 200)
        page = r.json()
        check_schema(self, page, "PlanList")
        self.assertEqual([p["id"] for p in page["items"]], [cancelled] + ids[::-1])  # newest first
        self.assertIsNone(page["next_cursor"])

        seen = []
        cursor = None
        pages = 0
        while True:
            q = "/v1/plans?limit=2" + ("&cursor=" + cursor if cursor else "")
            page = self.server.request("GET", q).json()
            check_schema(self, page, "PlanList")
            self.assertLessEqual(len(page["items"]), 2)
            seen += [p["id"] for p in page["items"]]
            pages += 1
            cursor = page["next_cursor"]
            if not cursor:
                break
            self.assertLess(pages, 5)
        self.assertEqual(seen, [cancelled] + ids[::-1])
        self.assertEqual(pages, 2)

        page = self.server.request("GET", "/v1/plans?status=succeeded").json()
        self.assertEqual(sorted(p["id"] for p in page["items"]), sorted(ids))
        page = self.server.request("GET", "/v1/plans?status=cancelled&limit=10").json()
        self.assertEqual([p["id"] for p in page["items"]], [cancelled])
        page = self.server.request("GET", "/v1/plans?status=failed").json()
        self.assertEqual(page, {"items": [], "next_cursor": None})

        for query, parameter in [("status=done", "status"), ("limit=0", "limit"), ("limit=1001", "limit"),
                                 ("limit=two", "limit"), ("limit=-1", "limit"), ("cursor=garbage!", "cursor")]:
            self.assert_problem(self.server.request("GET", "/v1/plans?" + query), 400, parameter=parameter)


class LongPollTest(ServerTest):
    server_args = ("--workers", "1")

    def test_long_poll(self):
        running = self.submit(BIG_PLAN)
        queued = self.submit(BIG_PLAN)
        self.wait_for(running, {"running"})
        # A running plan changes (progress) well before the timeout.
        _, before = self.status(running)
        t0 = time.monotonic()
        r, doc = self.status(running, "?wait=10")
        self.assertLess(time.monotonic() - t0, 5.0)
        self.assertEqual(r.header("Retry-After"), "1")
        self.assertTrue(doc["status"] != before["status"] or doc["progress"] != before["progress"])
        # A queued plan behind it does not change: the answer comes after ~wait seconds.
        t0 = time.monotonic()
        r, doc = self.status(queued, "?wait=1.5")
        elapsed = time.monotonic() - t0
        self.assertEqual(doc["status"], "queued")
        self.assertGreater(elapsed, 1.3)
        self.assertLess(elapsed, 3.0)
        # Cancelling wakes a long-poll at once.
        result = {}

        def poll():
            result["r"] = self.server.request("GET", "/v1/plans/%s?wait=20" % queued)
            result["t"] = time.monotonic()

        t = threading.Thread(target=poll)
        t.start()
        time.sleep(0.3)
        t_cancel = time.monotonic()
        self.assertEqual(self.server.request("DELETE", "/v1/plans/" + queued).status, 200)
        t.join(10)
        self.assertEqual(result["r"].json()["status"], "cancelled")
        self.assertLess(result["t"] - t_cancel, 1.0)
        # A finished plan answers at once; wait out of range is a 400 naming it.
        t0 = time.monotonic()
        _, doc = self.status(queued, "?wait=30")
        self.assertLess(time.monotonic() - t0, 0.5)
        for bad in ["31", "-1", "abc", "1e3", ""]:
            self.assert_problem(self.server.request("GET", "/v1/plans/%s?wait=%s" % (running, bad)), 400,
                                parameter="wait")
        self.server.request("DELETE", "/v1/plans/" + running)


def read_events(resp, limit_seconds=30):
    """Reads a text/event-stream to its end: returns [(event, data or None, id)], comments count."""
    events, comments = [], 0
    event, data, eid = None, [], None
    deadline = time.monotonic() + limit_seconds
    while time.monotonic() < deadline:
        line = resp.readline()
        if not line:
            break
        line = line.decode("utf-8").rstrip("\r\n")
        if line == "":
            if event is not None or data:
                events.append((event or "message", "\n".join(data) if data else None, eid))
            event, data, eid = None, [], None
        elif line.startswith(":"):
            comments += 1
        else:
            field, _, value = line.partition(":")
            value = value[1:] if value.startswith(" ") else value
            if field == "event":
                event = value
            elif field == "data":
                data.append(value)
            elif field == "id":
                eid = value
    return events, comments


class EventStreamTest(ServerTest):
    server_args = ("--workers", "1", "--heartbeat", "0.2")

    def test_events(self):
        plan = plan_request(days=28, workers=1, nights=27)  # about a second
        plan_id = self.submit(plan)
        conn = self.server.connection()
        try:
            conn.request("GET", "/v1/plans/%s/events" % plan_id, headers={"X-Request-Id": "sse-1"})
            resp = conn.getresponse()
            self.assertEqual(resp.status, 200)
            self.assertTrue(resp.getheader("Content-Type").startswith("text/event-stream"))
            self.assertEqual(resp.getheader("X-Request-Id"), "sse-1")
            t0 = time.monotonic()
            events, comments = read_events(resp)
            self.assertLess(time.monotonic() - t0, 30)
        finally:
            conn.close()
        names = [e[0] for e in events]
        self.assertGreaterEqual(names.count("progress"), 2, names)
        self.assertEqual(names.count("status"), 1, names)
        self.assertEqual(names[-1], "status")
        self.assertGreater(comments, 0, "heartbeat comments")
        versions = []
        for name, data, eid in events:
            doc = json.loads(data)
            check_schema(self, doc, "PlanStatus")
            self.assertEqual(doc["id"], plan_id)
            versions.append(int(eid))
            if name == "progress":
                self.assertIn(doc["status"], ("queued", "running"))
        self.assertEqual(versions, sorted(versions))
        self.assertEqual(json.loads(events[-1][1])["status"], "succeeded")
        self.assertTrue(any(json.loads(d)["progress"]["workers"][0]["iteration"] > 0 for _, d, _ in events[:-1]))

    def test_events_of_finished_and_unknown_plans(self):
        plan_id = self.submit(SMALL_PLAN)
        self.wait_for(plan_id, {"succeeded"})
        conn = self.server.connection()
        try:
            conn.request("GET", "/v1/plans/%s/events" % plan_id)
            resp = conn.getresponse()
            events, _ = read_events(resp, 5)
            # The stream ended; the connection is kept alive for the next request.
            r = self.server.request("GET", "/healthz", conn=conn)
            self.assertEqual(r.status, 200)
        finally:
            conn.close()
        self.assertEqual([e[0] for e in events], ["status"])
        self.assertEqual(json.loads(events[0][1])["status"], "succeeded")
        self.assert_problem(self.server.request("GET", "/v1/plans/%s/events" % ("f" * 32)), 404)


class QueueFullTest(ServerTest):
    server_args = ("--workers", "1", "--queue-limit", "1")

    def test_queue_full(self):
        first = self.submit(BIG_PLAN)
        self.wait_for(first, {"running"})
        second = self.submit(BIG_PLAN)
        statuses = []
        for _ in range(3):
            r = self.server.request("POST", "/v1/plans", BIG_PLAN)
            statuses.append(r.status)
            if r.status == 503:
                self.assert_problem(r, 503)
                self.assertRegex(r.header("Retry-After"), r"^[1-9]\d*$")
        self.assertEqual(statuses, [503, 503, 503])
        # Cancelling the queued plan frees the slot.
        self.assertEqual(self.server.request("DELETE", "/v1/plans/" + second).status, 200)
        third = self.submit(SMALL_PLAN)
        for plan_id in (first, third):
            self.server.request("DELETE", "/v1/plans/" + plan_id)


class IdempotencyTest(ServerTest):
    def test_same_key_same_body_replays(self):
        key = {"Idempotency-Key": "retry-1"}
        first = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=key)
        self.assertEqual(first.status, 202, first.body)
        plan_id = first.json()["id"]
        self.assertIsNone(first.header("Idempotent-Replayed"))
        # The body re-serialised differently is still the same request.
        again = self.server.request("POST", "/v1/plans", json.dumps(SMALL_PLAN, indent=2).encode(),
                                    headers=dict(key, **{"Content-Type": "application/json"}))
        self.assertEqual(again.status, 202, again.body)
        check_schema(self, again.json(), "PlanCreated")
        self.assertEqual(again.json()["id"], plan_id)
        self.assertEqual(again.header("Location"), "/v1/plans/" + plan_id)
        self.assertEqual(again.header("Idempotent-Replayed"), "true")
        self.wait_for(plan_id, ("succeeded",))
        after = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=key)
        self.assertEqual(after.status, 202)
        self.assertEqual(after.json()["id"], plan_id)
        self.assertEqual(after.json()["status"], "succeeded")
        page = self.server.request("GET", "/v1/plans").json()
        self.assertEqual([p["id"] for p in page["items"]], [plan_id])
        # Without a key, or with another, a new plan.
        self.assertNotEqual(self.submit(SMALL_PLAN), plan_id)
        other = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers={"Idempotency-Key": "retry-2"})
        self.assertNotEqual(other.json()["id"], plan_id)

    def test_same_key_different_body_is_422(self):
        key = {"Idempotency-Key": "k-422"}
        first = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=key)
        self.assertEqual(first.status, 202)
        r = self.server.request("POST", "/v1/plans", plan_request(days=3), headers=key)
        doc = self.assert_problem(r, 422)
        self.assertTrue(doc["type"].endswith("idempotency-key-reused"), doc)
        self.assertIn(first.json()["id"], doc["detail"])

    def test_bad_key_is_400(self):
        r = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers={"Idempotency-Key": "x" * 256})
        self.assert_problem(r, 400, parameter="Idempotency-Key")


class ApiKeysTest(ServerTest):
    def setUp(self):
        import tempfile
        self.keys_dir = tempfile.mkdtemp(prefix="vigil-keys-")
        self.keys_file = os.path.join(self.keys_dir, "keys")
        with open(self.keys_file, "w") as f:
            f.write("# API keys\nkey-alice alice\n\nkey-bob   bob\nkey-alice-2 alice\nkey-anon\n")
        self.server_args = ("--api-keys", self.keys_file)
        super().setUp()

    def tearDown(self):
        super().tearDown()
        import shutil
        shutil.rmtree(self.keys_dir, ignore_errors=True)

    def as_(self, key):
        return {"Authorization": "Bearer " + key}

    def test_requests_without_a_valid_key_are_401(self):
        for method, path, body in (("GET", "/v1/plans", None), ("POST", "/v1/plans", SMALL_PLAN),
                                   ("GET", "/v1/plans/" + "0" * 32, None),
                                   ("POST", "/v1/simulations", SIMULATION)):
            for headers in ({}, self.as_("wrong"), {"Authorization": "Basic a2V5LWFsaWNlOg=="}):
                r = self.server.request(method, path, body, headers=headers)
                self.assert_problem(r, 401)
                self.assertTrue(r.header("WWW-Authenticate").startswith("Bearer"), r.headers)
        # Operations endpoints stay open.
        self.assertEqual(self.server.request("GET", "/healthz").status, 200)
        self.assertEqual(self.server.request("GET", "/metrics").status, 200)
        r = self.server.request("POST", "/v1/simulations", SIMULATION, headers=self.as_("key-anon"))
        self.assertEqual(r.status, 200, r.body)

    def test_a_key_sees_only_its_own_plans(self):
        r = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=self.as_("key-alice"))
        self.assertEqual(r.status, 202, r.body)
        alice = r.json()["id"]
        r = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=self.as_("key-bob"))
        bob = r.json()["id"]
        for path in ("", "/result", "/events"):
            r = self.server.request("GET", "/v1/plans/" + alice + path, headers=self.as_("key-bob"))
            self.assert_problem(r, 404)
        r = self.server.request("DELETE", "/v1/plans/" + alice, headers=self.as_("key-bob"))
        self.assert_problem(r, 404)
        # Another key with the same name is the same owner.
        for key in ("key-alice", "key-alice-2"):
            deadline = time.monotonic() + 30
            while True:
                r = self.server.request("GET", "/v1/plans/%s?wait=1" % alice, headers=self.as_(key))
                self.assertEqual(r.status, 200, r.body)
                if r.json()["status"] == "succeeded":
                    break
                self.assertLess(time.monotonic(), deadline)
            self.assertEqual(self.server.request("GET", "/v1/plans/%s/result" % alice,
                                                 headers=self.as_(key)).status, 200)
        listed = self.server.request("GET", "/v1/plans", headers=self.as_("key-alice")).json()
        self.assertEqual([p["id"] for p in listed["items"]], [alice])
        listed = self.server.request("GET", "/v1/plans", headers=self.as_("key-bob")).json()
        self.assertEqual([p["id"] for p in listed["items"]], [bob])
        self.assertEqual(self.server.request("GET", "/v1/plans", headers=self.as_("key-anon")).json()["items"], [])
        # Idempotency keys are per owner.
        key = {"Idempotency-Key": "shared"}
        a = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=dict(self.as_("key-alice"), **key))
        b = self.server.request("POST", "/v1/plans", SMALL_PLAN, headers=dict(self.as_("key-bob"), **key))
        self.assertEqual((a.status, b.status), (202, 202))
        self.assertNotEqual(a.json()["id"], b.json()["id"])

    def test_bad_keys_file_fails_start(self):
        for content, message in (("", "no keys"), ("k1 a\nk1 b\n", "duplicate")):
            with open(self.keys_file, "w") as f:
                f.write(content)
            p = subprocess.run([BINARY, "serve", "--memory", "--port", "0", "--api-keys", self.keys_file],
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, timeout=15)
            self.assertNotEqual(p.returncode, 0)
            self.assertIn(message, p.stderr)
        p = subprocess.run([BINARY, "serve", "--memory", "--port", "0", "--api-keys", self.keys_file + ".missing"],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True, timeout=15)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("cannot read the API keys file", p.stderr)


class ShutdownTest(unittest.TestCase):
    def test_sigterm_with_running_plan(self):
        server = Server("--workers", "1")
        try:
            r = server.request("POST", "/v1/plans", BIG_PLAN)
            self.assertEqual(r.status, 202)
            plan_id = r.json()["id"]
            server.request("POST", "/v1/plans", BIG_PLAN)  # and one queued
            deadline = time.monotonic() + 10
            while json.loads(server.request("GET", "/v1/plans/" + plan_id).body)["status"] != "running":
                self.assertLess(time.monotonic(), deadline)
                time.sleep(0.05)
            # An open event stream and an idle keep-alive connection do not hold the shutdown up.
            conn = server.connection()
            conn.request("GET", "/v1/plans/%s/events" % plan_id)
            resp = conn.getresponse()
            self.assertEqual(resp.status, 200)
            idle = server.connection()
            idle.request("GET", "/healthz")
            idle.getresponse().read()
        finally:
            code, seconds = server.stop(timeout=15)
        self.assertEqual(code, 0, "\n".join(server.log()[-20:]))
        self.assertLess(seconds, 10.0)
        log = "\n".join(server.log())
        self.assertIn("received SIGTERM", log)
        conn.close()
        idle.close()


def main():
    global BINARY
    parser = argparse.ArgumentParser()
    parser.add_argument("--binary", required=True, help="the vigil executable")
    args, rest = parser.parse_known_args()
    BINARY = os.path.abspath(args.binary)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
