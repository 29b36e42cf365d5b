openapi: 3.1.0
info:
  title: vigil
  version: 0.1.0
  summary: Light and sleep schedules for shift workers from a physiology-based alertness model.
  license:
    name: Proprietary
    identifier: LicenseRef-vigil
  description: |
    vigil simulates the hybrid Phillips-Robinson model (and, for comparison, the full PR and the
    three-process models) of the circadian clock and sleep pressure, and plans light and sleep for
    the workers of a roster so that they are alert on shift.

    `vigil serve` serves this document (also at `GET /openapi.yaml`). The command line gives the
    same documents: `vigil simulate FILE|-` prints a `SimulationResult`, `vigil optimize FILE|-` a
    `PlanResult`, and both print a `Problem` on standard error for invalid input.

    **Plans are asynchronous jobs.** `POST /v1/plans` validates the roster and queues it (202 with
    `Location: /v1/plans/{id}`); CPU workers plan the roster's workers in parallel. Follow a plan by
    polling `GET /v1/plans/{id}` (it carries `Retry-After` while the plan is unfinished, and
    `?wait=SECONDS` long-polls until the plan changes), or by the Server-Sent Events of
    `GET /v1/plans/{id}/events`; then fetch `GET /v1/plans/{id}/result`, or one worker's figure
    (`GET /v1/plans/{id}/workers/{worker}/plot.svg`) or calendar
    (`GET /v1/plans/{id}/workers/{worker}/schedule.ics`). `DELETE /v1/plans/{id}` cancels a queued
    or running plan. Plan ids are 128 random bits (32 hex digits). A roster may also be submitted
    as `text/csv` (`worker,start,end`, settings in the query).

    **Errors** are RFC 9457 problem documents (`application/problem+json`, schema `Problem`) whose
    `errors` name each offending field of the request body by an RFC 6901 JSON Pointer (or a query
    parameter by `parameter`). On every path: an unknown path is 404; a method the path does not
    offer is 405 with an `Allow` header; a request body that is not `application/json` (or, for
    `POST /v1/plans` only, `text/csv`; a `charset` parameter, if any, must be UTF-8) is 415 with
    `Accept-Post`; an `Accept` header that allows none of an operation's media types (those of
    its 200 or 202 response; `application/problem+json` errors are sent whatever `Accept` says) is
    406 with `Vary: Accept` (`POST /v1/simulations` offers two, every other operation one); a body over the server's limit
    (`--body-limit`, default 1 MiB; `--history-body-limit`, default 32 MiB, for
    `POST /v1/histories`) is 413; request headers over 16 KiB are 431; a request that is
    not valid HTTP/1.1 is 400; a client that does not send its whole request within
    `--request-timeout` (default 30 s) is disconnected. `Expect: 100-continue` is honored: the
    server answers 100 Continue, or the final error at once if it would refuse the body.

    **HEAD.** Every `GET` operation has a `head` twin: the same status and headers (`Content-Length`
    says how long the body would be), no body, and never a wait (a long-poll answers at once,
    an event stream with its opening headers).

    **Request ids.** A client may send `X-Request-Id` (characters other than letters, digits and
    `. _ : @ / + = -` are removed; at most 128 are kept); otherwise the server makes one. Every
    response carries it back in `X-Request-Id`, and the server's log line for the request names it.

    **Traces.** A W3C `traceparent` header (version 00: lowercase hex, ids not all zeros) makes
    the request a span of the caller's trace; without one (or with an invalid one) the request
    starts a new trace. Every response carries `traceparent` with the request's own span id, and
    the server's log line names `trace_id` and `span_id`.

    **Conditional requests.** The status document, result, plot and calendar carry an `ETag`;
    send it back in `If-None-Match` (a list, `*`, weak comparison) to get 304 Not Modified
    without a body while it still holds. A finished plan's result, plots and calendars never
    change: strong ETags and `Cache-Control: private, max-age=31536000, immutable`; the status
    document has a weak ETag (its version) and `Cache-Control: no-cache`. A long-poll
    (`?wait=`) whose `If-None-Match` holds answers 304 only when the wait ends without a change.
    Responses whose content depends on `Accept` (and, with API keys, on `Authorization`) say so in
    `Vary`.

    **Rate limits.** With `--rate-limit`, each API key (each client address without keys) has a
    token bucket on the /v1 operations: every request to a /v1 path takes a token (from its
    key's bucket when it presents a valid key, else from its client address's) and every answer
    the server routes carries `RateLimit-Policy` and `RateLimit`
    (draft-ietf-httpapi-ratelimit-headers), refusals included (401, 404, 405, 406, 415, 422...); a
    request past the limit is 429 (`rate-limited`) with `Retry-After`. A refusal sent instead of
    `100 Continue` carries them too; only the answers given before a request can be routed (400 not
    HTTP/1.1, 413, 431, 503 busy) carry none.
servers:
  - url: http://127.0.0.1:8080
    description: vigil serve with its defaults
tags:
  - name: simulations
    description: Synchronous model runs for one worker.
  - name: assessments
    description: A roster's fatigue risk as it is (no optimization), and alternatives ranked.
  - name: plans
    description: Asynchronous roster plans (jobs).
  - name: operations
    description: Health, readiness, metrics and this document.
security: []
paths:
  /v1/simulations:
    parameters:
      - $ref: '#/components/parameters/XRequestId'
    post:
      operationId: simulate
      tags: [simulations]
      summary: Simulate one worker over a horizon (synchronous).
      description: |
        Runs the model on a CPU thread of the server's simulation pool (never on the threads
        serving connections) and answers with the result. The same document as
        `vigil simulate`.

        The answer's media type follows the `Accept` header: `application/json` (the default:
        no `Accept`, `*/*`, `application/*`, or a tie) or `image/svg+xml`, the simulation's figure
        (alertness, sleep shaded, the sampled light, the request's shifts, local clock times; the
        same as `render_simulation_svg`). An `Accept` that allows neither is 406. Errors are
        problem documents whatever was asked for. Responses carry `Vary: Accept`.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/SimulationRequest'}
            examples:
              nightShifts:
                summary: Three night shifts, spontaneous sleep
                value:
                  start: "2026-03-02T12:00:00+01:00"
                  end: "2026-03-06T12:00:00+01:00"
                  shifts:
                    - {start: "2026-03-02T23:00:00+01:00", end: "2026-03-03T07:00:00+01:00"}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: |
            The simulated traces, sleep episodes and summary (JSON), or their figure (SVG) when
            `Accept` prefers `image/svg+xml`.
          headers:
            Vary: {$ref: '#/components/headers/Vary'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SimulationResult'}
            image/svg+xml:
              schema: {$ref: '#/components/schemas/SvgDocument'}
        '400': {$ref: '#/components/responses/MalformedJson'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '413': {$ref: '#/components/responses/PayloadTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/InvalidRequest'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500':
          description: The numerical solver failed, or an internal error.
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '503': {$ref: '#/components/responses/ServerBusy'}
  /v1/histories:
    parameters:
      - $ref: '#/components/parameters/XRequestId'
    post:
      operationId: readHistory
      tags: [simulations]
      summary: Read a wearable's CSV export into a history (synchronous).
      description: |
        The body is a wearable's export as it comes (generic time,lux,asleep; Philips Actiware;
        ActiGraph ActiLife epochs), read as `history.export` reads it, and the answer is the
        `history` member it makes (`start` and `epochs`, asleep as the device scored it), to put
        into a simulation request or a plan's worker, with `history_import` and `warnings`. A
        19-day 30-s export is about 5 MB: this operation's body limit is the server's
        `--history-body-limit` (default 32 MiB), not `--body-limit`. See
        "Wearable exports" in docs/api.md.
      parameters:
        - {name: format, in: query, schema: {type: string, enum: [auto, generic, actiware, actigraph], default: auto}}
        - name: device_clock
          in: query
          description: local (the timezone parameter, else UTC), utc, +HH:MM (URL-encode + as %2B) or an IANA zone.
          schema: {type: string, default: local}
        - {name: timezone, in: query, description: IANA time zone of the answer's times (and of local)., schema: {type: string}}
        - name: until
          in: query
          description: Epochs at or after this ISO-8601 date-time (the start the history leads up to) are left out.
          schema: {type: string}
      requestBody:
        required: true
        content:
          text/csv:
            schema: {type: string}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The history and what the export was read as.
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema:
                type: object
                required: [history, history_import]
                properties:
                  history: {$ref: '#/components/schemas/History'}
                  history_import: {$ref: '#/components/schemas/HistoryImport'}
                  warnings: {type: array, items: {$ref: '#/components/schemas/Warning'}}
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '413': {$ref: '#/components/responses/PayloadTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/InvalidRequest'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '503': {$ref: '#/components/responses/ServerBusy'}
  /v1/assessments:
    parameters:
      - $ref: '#/components/parameters/XRequestId'
    post:
      operationId: assessRoster
      tags: [assessments]
      summary: Score a roster's fatigue risk, or rank alternative rosters (synchronous).
      description: |
        No optimization: each worker's sleep is the model's own spontaneous sleep under the
        worker's life constraints (workplace light, commutes, commitments; as a plan's spontaneous
        baseline), or the sleep they recorded (`sleep`). Per shift: the predicted KSS (mean, peak,
        minutes at KSS >= 7), minimum alertness and a risk level from `risk_thresholds`; per
        worker and per roster, totals and roster warnings. KSS is a model prediction (Postnova et
        al. 2018's linear map of the homeostatic and circadian drives); PVT lapses are not
        predicted (`expected_lapses` is null). With `alternatives` in place of `workers`, every
        alternative is scored under the same settings and ranked by `ranking_criterion`.

        Answered at once on the request pool: 1,000 workers x 28 days with `"traces": false`
        (about 1.5 MB) costs about 6 CPU-seconds, about 3 s on two idle cores (docs/benchmarks.md). This operation's
        body limit is the server's `--assessment-body-limit` (default 8 MiB), not `--body-limit`;
        a larger body is 413, and at most 2,000 workers are allowed per request (422), with
        traces at most 500,000 trace samples in all (422 naming /traces). Also
        `text/csv`: the rows of a CSV plan roster, settings in the query. See
        "Assessments" in docs/api.md.
      parameters:
        - {name: timezone, in: query, description: 'text/csv only: IANA time zone of the rows.', schema: {type: string}}
        - {name: horizon_start, in: query, description: 'text/csv only.', schema: {type: string}}
        - {name: horizon_end, in: query, description: 'text/csv only.', schema: {type: string}}
        - {name: traces, in: query, description: 'text/csv only.', schema: {type: boolean, default: true}}
        - {name: elevated_kss_peak, in: query, description: 'text/csv only: risk_thresholds.elevated_kss_peak.', schema: {type: number}}
        - {name: high_kss_peak, in: query, description: 'text/csv only: risk_thresholds.high_kss_peak.', schema: {type: number}}
        - {name: high_minutes_kss_7_or_more, in: query, description: 'text/csv only.', schema: {type: number}}
        - {name: workplace_lux, in: query, description: 'text/csv only.', schema: {type: number}}
        - {name: commute_before_minutes, in: query, description: 'text/csv only.', schema: {type: number}}
        - {name: commute_after_minutes, in: query, description: 'text/csv only.', schema: {type: number}}
        - {name: commute_lux, in: query, description: 'text/csv only.', schema: {type: number}}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/AssessmentRequest'}
            examples:
              nightsAgainstDays:
                summary: Two alternative rosters for one nurse, compared
                value:
                  horizon: {start: "2026-03-02T00:00:00+01:00", end: "2026-03-08T00:00:00+01:00"}
                  traces: false
                  alternatives:
                    - name: nights
                      workers:
                        - id: nurse-1
                          shifts:
                            - {start: "2026-03-03T23:00:00+01:00", end: "2026-03-04T07:00:00+01:00"}
                            - {start: "2026-03-04T23:00:00+01:00", end: "2026-03-05T07:00:00+01:00"}
                    - name: days
                      workers:
                        - id: nurse-1
                          shifts:
                            - {start: "2026-03-03T07:00:00+01:00", end: "2026-03-03T15:00:00+01:00"}
                            - {start: "2026-03-04T07:00:00+01:00", end: "2026-03-04T15:00:00+01:00"}
          text/csv:
            schema: {type: string}
            example: |
              worker,start,end
              nurse-1,2026-03-03T23:00:00+01:00,2026-03-04T07:00:00+01:00
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: |
            The assessment; with `Accept: image/svg+xml` its heat map of workers x days by each
            shift's risk, with `Accept: text/csv` its per-shift risk as a download
            (`attachment; filename="vigil-assessment-risk.csv"`). The views use no trace, so for
            them the assessment is computed without traces (the trace budget does not apply).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Assessment'}
              examples:
                ranked:
                  summary: Alternatives ranked (per-worker parts cut)
                  value:
                    kind: assessment
                    model: hybrid_pr
                    risk_thresholds: {elevated_kss_peak: 7, high_kss_peak: 8, high_minutes_kss_7_or_more: 120}
                    alternatives:
                      - name: nights
                        workers: []
                        totals: {shifts: 2, high_risk_shifts: 1, elevated_risk_shifts: 1, high_risk_shift_hours: 8,
                                 minutes_kss_7_or_more: 270, expected_lapses: null, kss_peak: 8.31}
                        warnings: []
                      - name: days
                        workers: []
                        totals: {shifts: 2, high_risk_shifts: 0, elevated_risk_shifts: 0, high_risk_shift_hours: 0,
                                 minutes_kss_7_or_more: 0, expected_lapses: null, kss_peak: 4.9}
                        warnings: []
                    ranking:
                      - {name: days, rank: 1, high_risk_shift_hours: 0, expected_lapses: null, minutes_kss_7_or_more: 0}
                      - {name: nights, rank: 2, high_risk_shift_hours: 8, expected_lapses: null, minutes_kss_7_or_more: 270}
                    ranking_criterion: "fewest high-risk shift-hours (the total length of the shifts rated high), then fewest expected PVT lapses (not predicted: skipped), then fewest minutes on shift at KSS >= 7, then alternative name"
                    predictions_note: "kss ... are model predictions"
            image/svg+xml:
              schema: {$ref: '#/components/schemas/RiskHeatmapSvg'}
            text/csv:
              schema: {$ref: '#/components/schemas/RiskCsv'}
        '400': {$ref: '#/components/responses/MalformedJson'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '413': {$ref: '#/components/responses/PayloadTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/InvalidRequest'}
        '500':
          description: The numerical solver failed, or an internal error.
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '503': {$ref: '#/components/responses/ServerBusy'}
  /v1/plans:
    parameters:
      - $ref: '#/components/parameters/XRequestId'
    post:
      operationId: createPlan
      tags: [plans]
      summary: Submit a roster to plan (asynchronous).
      description: |
        Validates the plan request at once (422 naming every offending field) and queues it. The
        queue is bounded (`--queue-limit`); when it is full the answer is 503 with `Retry-After`.
        Accepted plans are stored durably: after a restart or crash of the server, queued and
        interrupted plans run again and finished results stay readable until `--retention` passes.

        With an `Idempotency-Key`, a retry with the same key and an equal body answers 202 with the
        original plan (same id, its current status, `Idempotent-Replayed: true`) instead of queueing
        another; the same key with a different body is 422 (`idempotency-key-reused`). Keys are kept
        with their plans, across restarts.

        **CSV rosters.** With `Content-Type: text/csv` the body is a roster as rostering tools
        export it (RFC 4180; UTF-8, an optional byte-order mark, CRLF/LF/CR line ends, blank lines
        ignored): a header naming the columns `worker`, `start` and `end` (any order,
        case-insensitive, other columns ignored), then one row per shift. Times are ISO-8601 with
        `T` or a space between date and time; with the `timezone` parameter they may omit the
        offset and are read on that zone's wall clock. The settings come from the query parameters
        `objective`, `timezone`, `horizon_start`, `horizon_end` and `callback_url` (any other
        parameter is 400);
        the rest of the request takes its defaults. The horizon defaults to 24 h before the
        earliest shift until the end of the latest. The roster becomes the equivalent JSON
        `PlanRequest` (workers in the order of their first row), which is then validated, queued,
        matched against an `Idempotency-Key` and owned exactly like a JSON body. Errors in the body
        are 422 whose pointers name places in the CSV: `/csv` (the body as a whole), `/csv/header`,
        `/csv/line/N` (the record starting on physical line N, the header counted) and
        `/csv/line/N/worker`, `/csv/line/N/start`, `/csv/line/N/end`; a bad query parameter is 400
        naming it. In the query, `+` in a time's offset may be written as is or as `%2B`.

        Optional columns `kind` (`shift` or empty, `sleep`, `light`) and `lux` (required on light
        rows, 0..100000, empty elsewhere) carry each worker's history (`PlanWorker.history`):
        sleep and light rows become its `sleep` and `light`, starting at the worker's earliest such
        row and running to the plan window's start; a bad kind or lux is 422 naming
        `/csv/line/N/kind` or `/csv/line/N/lux`.
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
        - name: objective
          in: query
          description: Only with a `text/csv` body (ignored for JSON, which names its own).
          schema: {type: string, enum: [shift_alertness, cumulative_alertness], default: shift_alertness}
        - name: timezone
          in: query
          description: |
            Only with a `text/csv` body: the roster's IANA time zone. Its times may then omit the
            offset, and the plan's times are written in the zone (offsets change at DST switches).
          schema: {type: string, examples: [Europe/Berlin]}
        - name: horizon_start
          in: query
          description: |
            Only with a `text/csv` body: the horizon's start (ISO-8601; the offset optional with
            `timezone`). Default: 24 h before the earliest shift start.
          schema: {type: string, examples: ['2026-03-27T00:00:00+01:00']}
        - name: horizon_end
          in: query
          description: |
            Only with a `text/csv` body: the horizon's end (after `horizon_start`; at most 92 days
            later). Default: the latest shift or commitment end.
          schema: {type: string, examples: ['2026-03-30T08:00:00']}
        - name: callback_url
          in: query
          description: |
            Only with a `text/csv` body: the plan's `callback.url` (see `PlanRequest.callback`);
            errors in it are 422 at `/callback/url`.
          schema: {type: string, format: uri, maxLength: 2048, examples: ['https://hooks.example.com/vigil']}
        - name: workplace_lux
          in: query
          description: Only with a `text/csv` body — every worker's `workplace_light.lux`.
          schema: {type: number, minimum: 0, maximum: 100000}
        - name: commute_before_minutes
          in: query
          description: Only with a `text/csv` body — every worker's `commute_minutes.before`.
          schema: {type: number, minimum: 0, maximum: 240}
        - name: commute_after_minutes
          in: query
          description: Only with a `text/csv` body — every worker's `commute_minutes.after`.
          schema: {type: number, minimum: 0, maximum: 240}
        - name: commute_lux
          in: query
          description: Only with a `text/csv` body — the request's `commute_lux`.
          schema: {type: number, minimum: 0, maximum: 100000}
        - name: light_min_lux
          in: query
          description: Only with a `text/csv` body — the request's `light.min_lux`.
          schema: {type: number, minimum: 0, maximum: 100000}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/PlanRequest'}
            examples:
              threeNights:
                summary: One nurse, three night shifts
                value:
                  objective: shift_alertness
                  horizon: {start: "2026-03-02T08:00:00+01:00", end: "2026-03-05T07:00:00+01:00"}
                  light: {max_lux: 150, step_minutes: 15}
                  workers:
                    - id: night-nurse
                      shifts:
                        - {start: "2026-03-02T23:00:00+01:00", end: "2026-03-03T07:00:00+01:00"}
                        - {start: "2026-03-03T23:00:00+01:00", end: "2026-03-04T07:00:00+01:00"}
                        - {start: "2026-03-04T23:00:00+01:00", end: "2026-03-05T07:00:00+01:00"}
                      habitual_light: {'on': "06:00", 'off': "22:00", lux: 150}
                      tau_hours: 24.2
          text/csv:
            schema:
              type: string
              description: |
                A roster: the header `worker,start,end` (optional columns kind, lux, label), then
                one row per shift; rows of kind `sleep` / `light` are the worker's history, rows
                of kind `commitment` (lux optional, label optional) the worker's commitments.
            examples:
              berlinDst:
                summary: Two nurses across the spring-forward night (with ?timezone=Europe/Berlin)
                value: |
                  worker,start,end
                  night-nurse,2026-03-27 22:00,2026-03-28 06:00
                  night-nurse,2026-03-28 22:00,2026-03-29 06:00
                  night-nurse,2026-03-29 22:00,2026-03-30 06:00
                  day-nurse,2026-03-28 07:00,2026-03-28 15:00
                  day-nurse,2026-03-29 07:00,2026-03-29 15:00
      security: [{}, {bearerAuth: []}]
      responses:
        '202':
          description: Accepted and queued. Follow the plan at the URL in Location.
          headers:
            Location:
              description: The plan's status resource, /v1/plans/{id}.
              schema: {type: string, examples: [/v1/plans/3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60]}
            Idempotent-Replayed:
              description: Present (`true`) when this answers a retry with a known Idempotency-Key.
              schema: {type: string, enum: ['true']}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/PlanCreated'}
              examples:
                queued:
                  value:
                    id: 3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60
                    status: queued
                    created_at: "2026-03-01T10:00:00+00:00"
        '400':
          description: |
            The JSON body is malformed (`malformed-json`), a query parameter of a CSV roster is
            invalid (`invalid-parameter`, named by `parameter`), or the Idempotency-Key is not 1 to
            255 visible ASCII characters (`invalid-header`).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
              examples:
                timezone:
                  value:
                    type: https://vigil.dev/problems/invalid-parameter
                    title: Invalid query parameter
                    status: 400
                    detail: 'timezone: unknown time zone "Mars/Olympus"; expected an IANA name such as Europe/Berlin or America/New_York'
                    errors:
                      - {pointer: '', parameter: timezone, detail: 'unknown time zone "Mars/Olympus"; expected an IANA name such as Europe/Berlin or America/New_York'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404':
          description: |
            A worker's `continue_from.plan` names a plan of another owner (`plan-not-found`, as
            reading that plan would answer).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409':
          description: |
            A worker's `continue_from.plan` names a plan that is still queued or running
            (`plan-not-succeeded`); submit again once it has succeeded.
          headers:
            Retry-After:
              description: Seconds to wait before submitting again.
              schema: {type: integer, minimum: 1}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '413': {$ref: '#/components/responses/PayloadTooLarge'}
        '415':
          description: The request body is neither application/json nor text/csv.
          headers:
            Accept-Post:
              description: The media types the server takes here.
              schema: {type: string, const: 'application/json, text/csv'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '422':
          description: |
            The plan request is invalid (`invalid-request`, naming each field by JSON Pointer; for a
            CSV roster by a `/csv/...` pointer into the CSV), or its Idempotency-Key was used before
            with a different body (`idempotency-key-reused`).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
              examples:
                csvOverlap:
                  value:
                    type: https://vigil.dev/problems/invalid-request
                    title: Invalid request
                    status: 422
                    detail: '/csv/line/3: overlaps line 2 (worker w1); a worker''s shifts must not overlap'
                    errors:
                      - {pointer: /csv/line/3, detail: 'overlaps line 2 (worker w1); a worker''s shifts must not overlap'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/QueueFull'}
    get:
      operationId: listPlans
      tags: [plans]
      summary: List plans, newest first.
      parameters:
        - name: status
          in: query
          description: Only plans with this status.
          schema: {$ref: '#/components/schemas/PlanState'}
        - name: limit
          in: query
          description: The most items in one page.
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page (opaque).
          schema: {type: string}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: One page of status documents.
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/PlanList'}
              examples:
                onePage:
                  value:
                    items:
                      - id: 3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60
                        status: succeeded
                        progress:
                          workers_done: 1
                          workers_total: 1
                          workers: [{id: night-nurse, iteration: 412, objective: -21.5, days_planned: 3, days_total: 3}]
                        created_at: "2026-03-01T10:00:00+00:00"
                        started_at: "2026-03-01T10:00:00+00:00"
                        finished_at: "2026-03-01T10:00:01+00:00"
                    next_cursor: null
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: listPlansHead
      tags: [plans]
      summary: The headers of `GET /v1/plans`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      parameters:
        - name: status
          in: query
          description: Only plans with this status.
          schema: {$ref: '#/components/schemas/PlanState'}
        - name: limit
          in: query
          description: The most items in one page.
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page (opaque).
          schema: {type: string}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: One page of status documents (headers only).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: getPlan
      tags: [plans]
      summary: A plan's status and progress.
      description: |
        With `wait`, an unfinished plan's answer is held until the plan changes (a new status or
        progress) or `wait` seconds pass, whichever is first; a finished plan answers at once.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - name: wait
          in: query
          description: Long-poll for up to this many seconds.
          schema: {type: number, minimum: 0, maximum: 30, default: 0}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The status document.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            Retry-After:
              description: Present while the plan is queued or running; seconds before polling again.
              schema: {type: integer, examples: [1]}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/PlanStatus'}
              examples:
                running:
                  value:
                    id: 3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60
                    status: running
                    progress:
                      workers_done: 0
                      workers_total: 1
                      workers: [{id: night-nurse, iteration: 57, objective: -23.9, days_planned: 0, days_total: 3}]
                    created_at: "2026-03-01T10:00:00+00:00"
                    started_at: "2026-03-01T10:00:00+00:00"
                    finished_at: null
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: getPlanHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      parameters:
        - {$ref: '#/components/parameters/IfNoneMatch'}
        - name: wait
          in: query
          description: Long-poll for up to this many seconds.
          schema: {type: number, minimum: 0, maximum: 30, default: 0}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The status document (headers only).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            Retry-After: {description: Present while the plan is queued or running; seconds before polling again., schema: {type: integer, examples: [1]}}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    delete:
      operationId: cancelPlan
      tags: [plans]
      summary: Cancel a queued or running plan.
      description: |
        A queued plan is cancelled at once; a running one stops at its optimizer's next iteration
        (normally within 200 ms) and is kept with status `cancelled`. The server waits up to 200 ms
        for that: should the optimizer take longer (a loaded machine), the answer's status is still
        `running` and the `cancelled` record follows (watch it with `?wait=` or the event stream).
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: Cancelled (or, see above, stopping); the plan's status document.
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/PlanStatus'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409':
          description: The plan has already finished (succeeded, failed or cancelled).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}/result:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: getPlanResult
      tags: [plans]
      summary: A succeeded plan's result.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The plan, the same document as `vigil optimize`.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/PlanResult'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409':
          description: |
            The plan has not succeeded: it is queued or running (then with `Retry-After`), or it
            failed or was cancelled.
          headers:
            Retry-After:
              description: Present while the plan is queued or running.
              schema: {type: integer}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: getPlanResultHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}/result`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      parameters:
        - {$ref: '#/components/parameters/IfNoneMatch'}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The plan, the same document as `vigil optimize` (headers only).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409':
          description: 'The plan has not succeeded: it is queued or running (then with `Retry-After`), or it failed or was cancelled (headers only).'
          headers:
            Retry-After: {description: Present while the plan is queued or running., schema: {type: integer}}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}/workers/{worker}/plot.svg:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/WorkerId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: getWorkerPlot
      tags: [plans]
      summary: One worker's plan as an SVG figure.
      description: |
        The figure of a succeeded plan's worker, in the style of the paper's figures: the plan's
        alertness against the spontaneous baseline's (dashed), sleep shaded green (naps lighter),
        the plan's light as a red band whose depth is the illuminance, shifts as blue bars, the
        plan's local clock on the time axis (ticks every 6 h, day labels), the zero line, a legend
        and a title naming the worker, the objective and the summary. Self-contained SVG 1.1: no
        scripts, fonts, images or links; every text from the plan is XML-escaped. The same figure
        as `vigil optimize --svg DIR`.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The figure.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            image/svg+xml:
              schema: {$ref: '#/components/schemas/SvgDocument'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanOrWorkerNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanNotSucceeded'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: getWorkerPlotHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}/workers/{worker}/plot.svg`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      parameters:
        - {$ref: '#/components/parameters/IfNoneMatch'}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The figure (headers only).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanOrWorkerNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanNotSucceeded'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}/workers/{worker}/schedule.ics:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/WorkerId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: getWorkerCalendar
      tags: [plans]
      summary: One worker's plan as an iCalendar file (RFC 5545).
      description: |
        A `VCALENDAR` (`METHOD:PUBLISH`) for importing into calendar apps, with one `VEVENT` per
        item of the worker's `advice` (the list the result, the web page and its CSV download
        show): shifts (`SUMMARY` "Night shift", "Day shift", "Evening shift"), commutes ("Get
        ready and travel to work", "Travel home"), commitments (their label), sleep ("Sleep", "Nap") and light instructions
        ("Bright light (N lux)" above 500 lux, "Room light (N lux)" up to it, "Dim light (at
        most N lux)", "Avoid light (at most N lux)");
        `DESCRIPTION` is the advice's text. Shifts, commutes, commitments and sleep are
        `TRANSP:OPAQUE` (busy), light instructions `TRANSP:TRANSPARENT`; `CATEGORIES` Work,
        Personal, Sleep or Light. With `alarm_minutes` every event has a `VALARM`
        (`ACTION:DISPLAY`, `TRIGGER:-PT<N>M`, or `PT0S` for 0). Times are UTC (`DTSTART:20260302T070000Z`); UIDs are stable for a plan window and worker
        (re-importing a re-optimized plan replaces the events); `DTSTAMP` is the plan's finish
        time, so every download is the same file. Lines end in CRLF and are folded at 75 octets.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - name: alarm_minutes
          in: query
          required: false
          description: |
            A reminder this many minutes before each event (a whole number; 0: at its start). Any
            other value is a 400 problem whose `errors` name the parameter `alarm_minutes`.
          schema: {type: integer, minimum: 0, maximum: 10080}
          example: 15
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The calendar, as a download named after the worker.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            Content-Disposition:
              description: '`attachment; filename="<worker>.ics"` (the worker id made safe as a file name).'
              schema: {type: string, examples: ['attachment; filename="night-nurse.ics"']}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            text/calendar:
              schema:
                type: string
                description: An RFC 5545 iCalendar object (`charset=utf-8`).
              examples:
                withAlarms:
                  summary: "Two of a night nurse's events, with ?alarm_minutes=15"
                  value: "BEGIN:VCALENDAR\r\nVERSION:2.0\r\nPRODID:-//vigil//vigil light and sleep plan//EN\r\nCALSCALE:GREGORIAN\r\nMETHOD:PUBLISH\r\nX-WR-CALNAME:vigil plan: night-nurse\r\nBEGIN:VEVENT\r\nUID:369e40ebafc6f915-commute-1@vigil\r\nDTSTAMP:20260301T100001Z\r\nDTSTART:20260302T210000Z\r\nDTEND:20260302T220000Z\r\nSUMMARY:Get ready and travel to work\r\nDESCRIPTION:Get ready and travel to work (light about 100 lux). Planned by \r\n vigil for night-nurse.\r\nCATEGORIES:Work\r\nTRANSP:OPAQUE\r\nBEGIN:VALARM\r\nACTION:DISPLAY\r\nDESCRIPTION:Get ready and travel to work\r\nTRIGGER:-PT15M\r\nEND:VALARM\r\nEND:VEVENT\r\nBEGIN:VEVENT\r\nUID:369e40ebafc6f915-shift-1@vigil\r\nDTSTAMP:20260301T100001Z\r\nDTSTART:20260302T220000Z\r\nDTEND:20260303T060000Z\r\nSUMMARY:Night shift\r\nDESCRIPTION:Night shift. Planned by vigil for night-nurse.\r\nCATEGORIES:Work\r\nTRANSP:OPAQUE\r\nBEGIN:VALARM\r\nACTION:DISPLAY\r\nDESCRIPTION:Night shift\r\nTRIGGER:-PT15M\r\nEND:VALARM\r\nEND:VEVENT\r\nEND:VCALENDAR\r\n"
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanOrWorkerNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanNotSucceeded'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: getWorkerCalendarHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}/workers/{worker}/schedule.ics`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      parameters:
        - {$ref: '#/components/parameters/IfNoneMatch'}
        - name: alarm_minutes
          in: query
          required: false
          description: As for `GET`.
          schema: {type: integer, minimum: 0, maximum: 10080}
          example: 15
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The calendar, as a download named after the worker (headers only).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            Content-Disposition: {description: '`attachment; filename="<worker>.ics"` (the worker id made safe as a file name).', schema: {type: string, examples: [attachment; filename="night-nurse.ics"]}}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/InvalidParameter'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanOrWorkerNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanNotSucceeded'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}/risk.svg:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: getPlanRiskHeatmap
      tags: [plans]
      summary: The plan's per-shift fatigue risk as a heat map, spontaneous sleep against the plan.
      description: |
        A heat map of workers (rows) by local days (columns) in two panels, "spontaneous" (each
        worker's `baseline_shift_risk`: sleep as the model predicts it without the plan) and
        "plan" (`shift_risk`). A cell is a worker's shifts starting on one local date (the plan's
        `timezone` when the request named one, else each shift's written offset), coloured by the
        worst shift's risk: low pale blue, elevated orange, high wine (Paul Tol's colour-blind-safe
        colours, of distinct lightness), a high-risk cell also marked with a white corner
        triangle, the number of shifts when more than one; the legend names the levels in words;
        days without a shift are blank; each cell's tooltip gives the shifts' times, risk, KSS,
        minutes at KSS ≥ 7 and expected PVT lapses. The same figure as `vigil risk-view PLAN.json`.
        Self-contained SVG 1.1, every text XML-escaped; see `RiskHeatmapSvg` for its classes.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The heat map.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            image/svg+xml:
              schema: {$ref: '#/components/schemas/RiskHeatmapSvg'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanRiskNotAvailable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: getPlanRiskHeatmapHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}/risk.svg`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out).
      parameters:
        - {$ref: '#/components/parameters/IfNoneMatch'}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The heat map (headers only).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanRiskNotAvailable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}/risk.csv:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: getPlanRiskCsv
      tags: [plans]
      summary: The plan's per-shift fatigue risk as CSV, spontaneous and plan.
      description: |
        One row per worker-shift, first every worker's spontaneous baseline (`schedule`
        "spontaneous", from `baseline_shift_risk`), then the plan (`schedule` "plan", from
        `shift_risk`); see `RiskCsv` for the columns. The same file as
        `vigil risk-view --csv PLAN.json`.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The CSV, as a download.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            Content-Disposition:
              description: '`attachment; filename="vigil-plan-<id>-risk.csv"`.'
              schema: {type: string, examples: ['attachment; filename="vigil-plan-0123456789abcdef0123456789abcdef-risk.csv"']}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            text/csv:
              schema: {$ref: '#/components/schemas/RiskCsv'}
              examples:
                oneNight:
                  summary: One night shift, high risk without the plan, elevated with it
                  value: "schedule,worker,timezone,shift_index,date,start,end,kind,kss_mean,kss_peak,minutes_kss_7_or_more,expected_lapses,alertness_min,risk\r\nspontaneous,night-nurse,,0,2026-03-02,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00,night,7.12,8.35,212.0,,-1.204,high\r\nplan,night-nurse,,0,2026-03-02,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00,night,6.40,7.52,96.0,,-0.622,elevated\r\n"
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanRiskNotAvailable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: getPlanRiskCsvHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}/risk.csv`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out).
      parameters:
        - {$ref: '#/components/parameters/IfNoneMatch'}
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The CSV (headers only).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control: {$ref: '#/components/headers/CacheControl'}
            Content-Disposition:
              description: '`attachment; filename="vigil-plan-<id>-risk.csv"`.'
              schema: {type: string}
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '304': {$ref: '#/components/responses/NotModified'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '409': {$ref: '#/components/responses/PlanRiskNotAvailable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /v1/plans/{id}/events:
    parameters:
      - $ref: '#/components/parameters/PlanId'
      - $ref: '#/components/parameters/XRequestId'
    get:
      operationId: streamPlanEvents
      tags: [plans]
      summary: A plan's progress as Server-Sent Events.
      description: |
        A `text/event-stream`. The first event is the plan's current status document; then one
        event per change (at most about ten a second). While the plan is queued or running the
        events are named `progress`; the last event is named `status` and carries the final status
        document, and then the stream ends. Each event's `id` is the record's version and its
        `data` one status document (schema `PlanStatus`) on one line. Comment lines
        (`: heartbeat`) keep idle streams open (every 15 s by default, `--heartbeat`).
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The event stream.
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
          content:
            text/event-stream:
              schema:
                type: string
                description: 'event: progress|status, id: <version>, data: <PlanStatus JSON>'
              examples:
                stream:
                  value: |
                    retry: 1000

                    event: progress
                    id: 3
                    data: {"id":"3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60","status":"running","progress":{"workers_done":0,"workers_total":1,"workers":[{"id":"night-nurse","iteration":57,"objective":-23.9,"days_planned":0,"days_total":3}]},"created_at":"2026-03-01T10:00:00+00:00","started_at":"2026-03-01T10:00:00+00:00","finished_at":null}

                    : heartbeat

                    event: status
                    id: 9
                    data: {"id":"3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60","status":"succeeded","progress":{"workers_done":1,"workers_total":1,"workers":[{"id":"night-nurse","iteration":412,"objective":-21.5,"days_planned":3,"days_total":3}]},"created_at":"2026-03-01T10:00:00+00:00","started_at":"2026-03-01T10:00:00+00:00","finished_at":"2026-03-01T10:00:01+00:00"}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
    head:
      operationId: streamPlanEventsHead
      tags: [plans]
      summary: The headers of `GET /v1/plans/{id}/events`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      security: [{}, {bearerAuth: []}]
      responses:
        '200':
          description: The event stream (headers only).
          headers:
            X-Request-Id: {$ref: '#/components/headers/XRequestId'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/PlanNotFound'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '500': {$ref: '#/components/responses/InternalError'}
        '503': {$ref: '#/components/responses/StoreUnavailable'}
  /healthz:
    get:
      operationId: health
      tags: [operations]
      summary: Liveness.
      responses:
        '200':
          description: The process serves requests.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Health'}
              examples:
                ok: {value: {status: ok}}
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '500': {$ref: '#/components/responses/InternalError'}
    head:
      operationId: healthHead
      tags: [operations]
      summary: The headers of `GET /healthz`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      responses:
        '200':
          description: The process serves requests (headers only).
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '500': {$ref: '#/components/responses/InternalError'}
  /readyz:
    get:
      operationId: ready
      tags: [operations]
      summary: Readiness to accept plans.
      responses:
        '200':
          description: The plan service is running and the server is not shutting down.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Health'}
              examples:
                ready: {value: {status: ready}}
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '503':
          description: Not ready (starting or shutting down, or the plan store cannot be reached).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
    head:
      operationId: readyHead
      tags: [operations]
      summary: The headers of `GET /readyz`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      responses:
        '200':
          description: The plan service is running and the server is not shutting down (headers only).
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '503':
          description: Not ready (starting or shutting down, or the plan store cannot be reached) (headers only).
  /metrics:
    get:
      operationId: metrics
      tags: [operations]
      summary: Prometheus metrics.
      description: |
        The Prometheus text format (0.0.4): `vigil_http_requests_total{route,method,code}`,
        `vigil_http_request_duration_seconds{route}` (histogram), `vigil_http_connections`,
        `vigil_plan_queue_depth`, `vigil_plans_running`, `vigil_plans_finished_total{outcome}`
        and `vigil_optimizer_seconds_total`.
      responses:
        '200':
          description: The metrics.
          content:
            text/plain:
              schema: {type: string}
              examples:
                some:
                  value: |
                    # TYPE vigil_plan_queue_depth gauge
                    vigil_plan_queue_depth 0
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '500': {$ref: '#/components/responses/InternalError'}
    head:
      operationId: metricsHead
      tags: [operations]
      summary: The headers of `GET /metrics`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      responses:
        '200':
          description: The metrics (headers only).
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '500': {$ref: '#/components/responses/InternalError'}
  /openapi.yaml:
    get:
      operationId: openapi
      tags: [operations]
      summary: This document.
      responses:
        '200':
          description: The OpenAPI document the server was built with.
          content:
            application/yaml:
              schema: {type: string}
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '500': {$ref: '#/components/responses/InternalError'}
    head:
      operationId: openapiHead
      tags: [operations]
      summary: The headers of `GET /openapi.yaml`, without its body.
      description: |
        Answered as `GET` would be (the same status and headers, with the `Content-Length` of the
        body it leaves out), and never waits: a long-poll answers at once, an event stream with
        its opening headers and no events.
      responses:
        '200':
          description: The OpenAPI document the server was built with (headers only).
        '400': {$ref: '#/components/responses/BadRequest'}
        '406': {$ref: '#/components/responses/NotAcceptable'}
        '500': {$ref: '#/components/responses/InternalError'}
components:
  schemas:
    DateTime:
      type: string
      format: date-time
      description: |
        RFC 3339 with an explicit offset, e.g. 2026-03-02T08:00:00+01:00. Every time in a response
        has one (in the request's `timezone`, when it names one), written to the second.
    LocalDateTime:
      type: string
      pattern: '^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}(:[0-9]{2}(\.[0-9]+)?)?$'
      description: |
        A wall-clock time without an offset, e.g. 2026-03-29T06:00:00: only in a request naming a
        `timezone`, which resolves it (a local time that does not exist or happens twice there is
        refused, 422); without a `timezone` it is 422.
      examples: ['2026-03-29T06:00:00']
    RequestDateTime:
      description: |
        A time in a request: a `DateTime` (with its offset), or, in a request naming a `timezone`,
        a `LocalDateTime` read on that zone's wall clock. Responses write every time as a `DateTime`.
      anyOf:
        - $ref: '#/components/schemas/DateTime'
        - $ref: '#/components/schemas/LocalDateTime'
    TimeZone:
      type: string
      description: |
        An IANA time zone (the server's tz database), e.g. Europe/Berlin. The request's times may
        then omit their offset, the habitual light follows the zone's wall clock across
        daylight-saving switches, and every time in the response is written with the zone's offset
        at that instant; the response echoes the zone. Without it the clock runs in the start's
        fixed offset.
      minLength: 1
      examples: [Europe/Berlin]
    SvgDocument:
      type: string
      description: |
        A self-contained SVG 1.1 document (no scripts, external fonts, images or style sheets).
        Its elements carry classes naming what they draw: `polyline.trace.plan` (the alertness),
        `polyline.trace.baseline` (plans: the spontaneous baseline), `rect.sleep.main`,
        `rect.sleep.nap`, `rect.shift`, `rect.light`, `text.tick-x`, `text.day-label`,
        `line.zero`, and the legend's `text.legend-label`.
    RiskHeatmapSvg:
      type: string
      description: |
        The per-shift risk heat map (`GET /v1/plans/{id}/risk.svg`; `POST /v1/assessments` with
        `Accept: image/svg+xml`): a self-contained SVG 1.1 document (no scripts, external fonts,
        images or style sheets). Its elements carry classes: `g.panel` (`data-name`: the panel,
        "spontaneous" / "plan", an alternative's name, or "" for one assessment) with
        `text.panel-title` and `text.panel-summary` (its shifts by risk); `rect.cell.risk-low`, `rect.cell.risk-elevated`, `rect.cell.risk-high`
        (one per worker-day with shifts; `data-date` the local date, `data-shifts` the count);
        `path.high-mark` (one per high-risk cell); `text.count` (cells with more than one shift);
        `text.worker-label` (one per worker); `text.day-label` (`data-date`),
        `text.weekday-label`, `text.month-label`; `text.absent` (a worker missing from an
        alternative); `g.legend`.
    RiskCsv:
      type: string
      description: |
        Per-shift risk as RFC 4180 CSV (`text/csv; charset=utf-8; header=present`, CRLF line
        ends, a header line; fields with a comma, quote, CR or LF quoted, quotes doubled), one
        row per worker-shift. Columns: `schedule` (plans: `spontaneous` or `plan`) or
        `alternative` (assessments of alternatives: its name), absent for a single assessment;
        then `worker`, `timezone` (empty when none is named), `shift_index` (0-based, as in the
        request), `date` (the local date the shift starts on), `start`, `end`, `kind`,
        `kss_mean`, `kss_peak` (2 decimals), `minutes_kss_7_or_more` (1 decimal),
        `expected_lapses` (2 decimals; empty when not predicted), `alertness_min` (3 decimals),
        `risk` (`low`, `elevated`, `high`). A text field starting with `=`, `+`, `-`, `@`, a tab or
        a CR is written with a leading `'` so that spreadsheets do not run it as a formula.
    ClockTime:
      type: string
      description: A wall-clock time "HH:MM", 00:00 to 24:00 (24:00 is the day's end).
      pattern: '^(([01][0-9]|2[0-3]):[0-5][0-9]|24:00)$'
    Interval:
      type: object
      required: [start, end]
      properties:
        start: {$ref: '#/components/schemas/RequestDateTime'}
        end: {$ref: '#/components/schemas/RequestDateTime'}
    SleepEpisode:
      type: object
      required: [start, end]
      description: Extra members (such as "kind", which plans return) are accepted and ignored.
      properties:
        start: {$ref: '#/components/schemas/RequestDateTime'}
        end: {$ref: '#/components/schemas/RequestDateTime'}
      additionalProperties: true
    LightSegment:
      type: object
      required: [start, end, lux]
      additionalProperties: false
      properties:
        start: {$ref: '#/components/schemas/RequestDateTime'}
        end: {$ref: '#/components/schemas/RequestDateTime'}
        lux: {type: number, minimum: 0, maximum: 100000}
    HabitualLight:
      type: object
      additionalProperties: false
      description: Daily light on the local wall clock; entrains the start state.
      properties:
        'on': {$ref: '#/components/schemas/ClockTime', default: "06:00"}
        'off': {$ref: '#/components/schemas/ClockTime', default: "22:00"}
        lux: {type: number, minimum: 0, maximum: 100000, default: 150}
    Observation:
      type: object
      required: [time, value]
      additionalProperties: false
      properties:
        time: {$ref: '#/components/schemas/RequestDateTime'}
        value: {type: number}
        sd: {type: number, exclusiveMinimum: 0, default: 1}
    History:
      type: object
      additionalProperties: false
      description: |
        What the worker slept and saw before the start (for a plan: before the plan window's start,
        preparation days included), replayed to find the start state instead of assuming the
        worker entrained to the habitual light. The state at history.start is chosen by
        start_state (default: the history's whole days looped until the state repeats);
        through the history the worker sleeps exactly as recorded (awake otherwise) and sees the
        recorded light (the habitual light where none is recorded). It covers [start, the
        request's start): every episode, light segment and epoch must lie inside it, and neither
        the sleep (episodes and asleep epochs together) nor the light (segments and recorded lux
        epochs together) may overlap. Only the hybrid_pr model replays a history. See "Starting
        from real data" in docs/api.md.
      properties:
        start:
          $ref: '#/components/schemas/RequestDateTime'
          description: |
            Before the request's start, at most 60 days before it. Required unless `export` is
            given (then the export's first epoch, or 60 days before the start if it is older).
        start_state:
          type: string
          enum: [equilibrated, habitual]
          default: equilibrated
          description: |
            The state at history.start: "equilibrated", the history's whole days replayed again and
            again from the habitual start until the pacemaker's state at the end of a pass repeats
            (at most 8 passes; as Arcascope's circadian package equilibrates); "habitual", entrained
            to habitual_light (vigil's behaviour before). See "The start of a history" in
            docs/science.md.
        epoch_sleep:
          type: object
          additionalProperties: false
          description: |
            How asleep epochs (epochs or export) become sleep episodes: "consolidated" applies
            Webster's rescoring rules (Cole et al. 1992), bridges wake bouts shorter than
            bridge_wake_minutes and drops episodes shorter than min_sleep_minutes; "raw" makes every
            run of asleep epochs an episode.
          properties:
            scoring: {type: string, enum: [consolidated, raw], default: consolidated}
            bridge_wake_minutes: {type: number, minimum: 0, maximum: 240, default: 30}
            min_sleep_minutes: {type: number, minimum: 0, maximum: 240, default: 30}
        export:
          type: object
          required: [csv]
          additionalProperties: false
          description: |
            A wearable's CSV export, read by vigil (instead of `epochs`): the generic
            time,lux,asleep[,activity], a Philips Actiware export (Date, Time, Activity, White
            Light, Sleep/Wake with 1 = wake, Off-Wrist Status, Interval Status) or an ActiGraph
            ActiLife epoch CSV (10-line header, Axis1 scored by Cole-Kripke, Lux), detected from
            the headers. Epochs at or after the start are left out (warned). Errors name
            /.../export/csv/line/N. See "Wearable exports" in docs/api.md.
          properties:
            csv: {type: string, description: The export's text.}
            format: {type: string, enum: [auto, generic, actiware, actigraph], default: auto}
            device_clock:
              type: string
              default: local
              description: |
                The clock of times written without an offset: "local" (the request's timezone with
                DST, else the start's offset), "utc", a fixed offset "+HH:MM" (a device that kept
                the offset it was set to) or an IANA zone.
        sleep:
          type: array
          description: What the worker slept (non-overlapping); awake otherwise.
          items:
            type: object
            required: [start, end]
            additionalProperties: false
            properties:
              start: {$ref: '#/components/schemas/RequestDateTime'}
              end: {$ref: '#/components/schemas/RequestDateTime'}
        light:
          type: array
          description: Measured light (non-overlapping); the habitual light elsewhere.
          items: {$ref: '#/components/schemas/LightSegment'}
        epochs:
          type: object
          required: [start, seconds]
          additionalProperties: false
          description: |
            A wearable's record: epoch i covers [start + i * seconds, start + (i + 1) * seconds).
            At least one of lux and asleep, equally long when both are given. Unscored epochs
            (asleep null) count as awake, and the response warns how many hours they make. Asleep
            epochs are consolidated into sleep episodes (epoch_sleep).
          properties:
            start: {$ref: '#/components/schemas/RequestDateTime'}
            seconds: {type: integer, minimum: 30, maximum: 3600}
            lux:
              type: array
              description: One value per epoch; null where not recorded (the habitual light then).
              items: {type: [number, 'null'], minimum: 0, maximum: 100000}
            asleep:
              type: array
              description: One value per epoch; null where not recorded (counted awake).
              items: {type: [integer, 'null'], enum: [0, 1, null]}
    HistorySleepEpisodes:
      type: array
      description: With a history, the sleep its replay used (diary episodes and consolidated epochs).
      items:
        type: object
        properties:
          start: {$ref: '#/components/schemas/DateTime'}
          end: {$ref: '#/components/schemas/DateTime'}
    HistoryInitialState:
      type: object
      description: With a history, the state its replay started from at history.start (exact).
      properties:
        time: {$ref: '#/components/schemas/DateTime'}
        x: {type: number}
        xc: {type: number}
        'n': {type: number}
        H: {type: number}
        asleep: {type: boolean}
    MarkerWithSpread:
      type: object
      properties:
        time: {$ref: '#/components/schemas/DateTime'}
        spread_minutes:
          type: number
          description: |
            Range (max - min) of this marker over the replays from the plausible starts (the
            habitual routine shifted every 3 h around the clock, and the habitual and equilibrated
            starts); 720 (half a cycle) means the record does not determine the phase.
    MarkerSpread:
      type: object
      description: With a history (absent with continue_from), every marker with its spread.
      properties:
        start_state: {type: string, enum: [equilibrated, habitual]}
        plausible_starts: {type: integer}
        equilibration:
          type: object
          properties:
            passes: {type: integer}
            residual: {type: number}
            converged: {type: boolean}
        history:
          type: object
          properties:
            cbt_min: {type: array, items: {$ref: '#/components/schemas/MarkerWithSpread'}}
            dlmo: {type: array, items: {$ref: '#/components/schemas/MarkerWithSpread'}}
        horizon:
          type: object
          description: A simulation's circadian_markers with their spread.
          properties:
            cbt_min: {type: array, items: {$ref: '#/components/schemas/MarkerWithSpread'}}
            dlmo: {type: array, items: {$ref: '#/components/schemas/MarkerWithSpread'}}
    HistoryImport:
      type: object
      description: With history.export, what it was read as.
      properties:
        format: {type: string, enum: [generic, actiware, actigraph]}
        device_clock: {type: string}
        epochs: {type: integer}
        epoch_seconds: {type: integer}
    InitialState:
      type: object
      required: [x, xc, 'n', H, asleep, source]
      description: |
        The model's state at the start (exact): the pacemaker x, xc, n, the homeostat H (nM; the
        three-process model's process S) and whether the worker is asleep. source: "entrained"
        (the periodic state under the habitual light), "history" (the end of the request's
        history) or "plan" (an earlier plan's state, continue_from).
      properties:
        x: {type: number}
        xc: {type: number}
        'n': {type: number}
        H: {type: number}
        asleep: {type: boolean}
        source: {type: string, enum: [entrained, history, plan]}
    CircadianMarkers:
      type: object
      required: [cbt_min, dlmo]
      description: |
        The circadian phase markers predicted inside the horizon (for a plan: the plan window),
        ascending, to the second: one core-body-temperature minimum per circadian cycle (a turn of
        the limit-cycle angle atan2(-xc, x)), 0.8 h after that cycle's lowest x (Jewett, Forger &
        Kronauer 1999), and each dim-light melatonin onset 7 h before a CBTmin (see
        docs/science.md).
      properties:
        cbt_min: {type: array, items: {$ref: '#/components/schemas/DateTime'}}
        dlmo: {type: array, items: {$ref: '#/components/schemas/DateTime'}}
    HistoryTrace:
      type: object
      required: [start, step_minutes, alertness, asleep, circadian_markers]
      description: |
        The last (up to) 3 days of the worker's replayed history, up to and including the plan
        window's start, as the hybrid PR model replays it: sample i at start + i * step_minutes,
        with the circadian markers predicted inside that span (the plot draws it greyed before the
        window).
      properties:
        start: {$ref: '#/components/schemas/DateTime'}
        step_minutes: {type: number}
        alertness: {type: array, items: {$ref: '#/components/schemas/NumberOrNull'}}
        asleep: {type: array, items: {type: integer, enum: [0, 1]}}
        circadian_markers: {$ref: '#/components/schemas/CircadianMarkers'}
    SimulationRequest:
      type: object
      required: [start, end]
      additionalProperties: false
      properties:
        model:
          type: string
          enum: [hybrid_pr, full_pr, three_process]
          default: hybrid_pr
        start: {$ref: '#/components/schemas/RequestDateTime'}
        end:
          $ref: '#/components/schemas/RequestDateTime'
          description: After start; the horizon is at most 92 days.
        habitual_light: {$ref: '#/components/schemas/HabitualLight'}
        light:
          type: array
          description: Light overrides inside the horizon (non-overlapping).
          items: {$ref: '#/components/schemas/LightSegment'}
        shifts:
          type: array
          description: Required wakefulness (non-overlapping, inside the horizon).
          items: {$ref: '#/components/schemas/Interval'}
        sleep:
          type: array
          description: |
            Explicit sleep episodes (beta = 1 inside them only); [] means never asleep; omit the
            member for spontaneous sleep. For full_pr the episodes are sleep opportunities: wake is
            required outside them and the model sleeps spontaneously inside them.
          items: {$ref: '#/components/schemas/SleepEpisode'}
        tau_hours: {type: number, minimum: 23, maximum: 26, default: 24.2}
        observations:
          type: array
          description: Measurements to calibrate value ~ theta1 * alertness + theta2 against.
          items: {$ref: '#/components/schemas/Observation'}
        step_minutes: {type: number, exclusiveMinimum: 0, maximum: 1440, default: 10}
        timezone: {$ref: '#/components/schemas/TimeZone'}
        history: {$ref: '#/components/schemas/History'}
    NumberOrNull:
      type: [number, 'null']
    Trace:
      type: object
      description: Sample i is at start + i * step_minutes. Fields a model lacks are omitted.
      properties:
        alertness: {type: array, items: {type: number}}
        asleep: {type: array, items: {type: integer, enum: [0, 1]}}
        light_lux: {type: array, items: {type: number}}
        H: {type: array, items: {type: number}}
        H_plus: {type: array, items: {type: number}}
        H_minus: {type: array, items: {type: number}}
        Dv: {type: array, items: {type: number}}
        Vm: {type: array, items: {type: number}}
        Vv: {type: array, items: {type: number}}
        W: {type: array, items: {type: number}}
        x: {type: array, items: {type: number}}
        xc: {type: array, items: {type: number}}
        'n': {type: array, items: {type: number}}
        phase: {type: array, items: {type: number}, description: 'unwrapped atan2(-xc, x) [rad]'}
        vas: {type: array, items: {$ref: '#/components/schemas/NumberOrNull'}}
        sss: {type: array, items: {$ref: '#/components/schemas/NumberOrNull'}}
        kss:
          type: array
          description: |
            Predicted Karolinska Sleepiness Scale (model prediction: Postnova et al. 2018, Eq. 23,
            -24.34 + 2.28 H - 1.74 C with C their circadian drive at X = x, Y = xc), clamped to
            1..9; null while asleep. PR models only.
          items: {$ref: '#/components/schemas/NumberOrNull'}
    Summary:
      type: object
      properties:
        cumulative_alertness: {type: number, description: 'integral of alertness over the horizon [h]'}
        shift_alertness: {type: number}
        shift_hours: {type: number}
        mean_alertness_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        min_alertness_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        sleep_hours: {type: number}
        sleep_episodes: {type: integer}
        model_steps: {type: integer}
        rhs_evaluations: {type: integer}
        mean_kss_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        kss_peak_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        minutes_kss_7_or_more_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
    SimulationResult:
      type: object
      required: [model, start, end, step_minutes, trace, sleep_episodes, summary, entrainment, initial_state,
                 circadian_markers]
      properties:
        model: {type: string, enum: [hybrid_pr, full_pr, three_process]}
        start: {$ref: '#/components/schemas/DateTime'}
        end: {$ref: '#/components/schemas/DateTime'}
        step_minutes: {type: number}
        trace: {$ref: '#/components/schemas/Trace'}
        sleep_episodes:
          type: array
          items: {$ref: '#/components/schemas/Interval'}
        summary: {$ref: '#/components/schemas/Summary'}
        entrainment:
          type: object
          description: How the start state (with a history, the state at history.start) was entrained.
          properties:
            days: {type: integer}
            residual: {type: number}
            converged: {type: boolean}
        initial_state: {$ref: '#/components/schemas/InitialState'}
        circadian_markers: {$ref: '#/components/schemas/CircadianMarkers'}
        calibration:
          type: object
          properties:
            theta1: {type: number}
            theta2: {type: number}
            nmse: {type: number, description: "the paper's weighted sum of squared residuals"}
            'n': {type: integer}
        predictions_note:
          type: string
          description: Says that `vas` and `sss` in the trace are model predictions.
        timezone:
          $ref: '#/components/schemas/TimeZone'
          description: The request's time zone (present only when the request names one).
        warnings:
          type: array
          description: |
            Present when a result needs a caveat, e.g. the habitual light does not entrain the
            worker's tau_hours (no periodic start state exists; entrainment.converged is false),
            the history's epochs hold hours with no sleep/wake scoring, its asleep epochs look
            inverted, an export's epochs were left out, off-wrist or missing, or the request's
            shifts break a roster rule (then with `rule` and the shift's `pointer`, e.g. `/shifts/3`).
          items: {$ref: '#/components/schemas/Warning'}
        history_sleep_episodes: {$ref: '#/components/schemas/HistorySleepEpisodes'}
        history_markers: {$ref: '#/components/schemas/CircadianMarkers'}
        history_initial_state: {$ref: '#/components/schemas/HistoryInitialState'}
        marker_spread: {$ref: '#/components/schemas/MarkerSpread'}
        history_import: {$ref: '#/components/schemas/HistoryImport'}
    Problem:
      type: object
      description: RFC 9457 problem details.
      required: [type, title, status, detail]
      properties:
        type: {type: string, format: uri}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        errors:
          type: array
          items:
            type: object
            required: [pointer, detail]
            properties:
              pointer: {type: string, description: 'RFC 6901 JSON Pointer into the request body ("" for the whole request)'}
              parameter: {type: string, description: 'The query parameter at fault, for errors in the URL.'}
              detail: {type: string}
    PlanState:
      type: string
      enum: [queued, running, succeeded, failed, cancelled]
    LightLimit:
      type: object
      required: [start, end]
      additionalProperties: false
      description: |
        Bounds on the tunable light inside [start, end) (anywhere in the plan window);
        min_lux = max_lux fixes the light. For exceptions (a dark bedroom, one brighter shift): the everyday light on shift is workplace_light, which a contradicting limit overrides.
      properties:
        start: {$ref: '#/components/schemas/RequestDateTime'}
        end: {$ref: '#/components/schemas/RequestDateTime'}
        min_lux: {type: number, minimum: 0, maximum: 100000, default: 0}
        max_lux:
          type: number
          minimum: 0
          maximum: 100000
          description: Defaults to light.max_lux.
    PlanWorker:
      type: object
      required: [id]
      additionalProperties: false
      properties:
        id:
          type: string
          pattern: '^[A-Za-z0-9._-]{1,64}$'
          description: Unique within the request.
        shifts:
          type: array
          maxItems: 300
          description: |
            Required wakefulness, inside the horizon, non-overlapping. Required (and not empty)
            with the objective shift_alertness.
          items: {$ref: '#/components/schemas/Interval'}
        habitual_light: {$ref: '#/components/schemas/HabitualLight'}
        tau_hours: {type: number, minimum: 23, maximum: 26, default: 24.2}
        light_limits:
          type: array
          maxItems: 750
          items: {$ref: '#/components/schemas/LightLimit'}
        history:
          $ref: '#/components/schemas/History'
          description: |
            What the worker recorded up to the plan window's start (preparation days included).
            With continue_from beside it, the history replays from the earlier plan's state at
            history.start instead of the entrained state.
        continue_from:
          $ref: '#/components/schemas/ContinueFrom'
        workplace_light: {$ref: '#/components/schemas/WorkplaceLight'}
        commute_minutes: {$ref: '#/components/schemas/CommuteMinutes'}
        commute_lux:
          type: number
          minimum: 0
          maximum: 100000
          description: The light of this worker's commutes (default the request's commute_lux).
        commitments:
          type: array
          maxItems: 200
          description: |
            Times the worker must be awake for their own life (children, appointments): no sleep
            or nap is planned over one, a sleep in progress ends at its start, and its light is
            fixed (lux, or else the habitual light). Inside the plan window; a commitment that
            overlaps a shift is 422 naming both, overlapping commitments are 422.
          items: {$ref: '#/components/schemas/Commitment'}
    WorkplaceLight:
      type: object
      additionalProperties: false
      description: |
        The light on every shift: `{"lux": 300}` fixes it (the worker cannot choose the ward's
        light), `{"min_lux": 100, "max_lux": 1000}` lets the plan choose inside the bounds
        (tunable lighting). It replaces light.max_lux on shifts (a ward may be brighter than a
        home); light_limits still narrow it, and a light limit that contradicts it is the
        exception that applies. Default `{"lux": 300}`: EN 12464-1 task lighting for health care,
        industry and control rooms (docs/science.md, "The worker's life").
      properties:
        lux: {type: number, minimum: 0, maximum: 100000}
        min_lux: {type: number, minimum: 0, maximum: 100000}
        max_lux: {type: number, minimum: 0, maximum: 100000}
    CommuteMinutes:
      type: object
      additionalProperties: false
      description: |
        Getting ready and travelling: the worker is awake and out of bed for `before` minutes
        before each shift and `after` minutes after it, at commute_lux. No sleep or nap overlaps
        them; a sleep before a shift ends when the commute starts. Commutes of back-to-back
        shifts are clipped at the neighbouring shift. 0 means none.
      properties:
        before: {type: number, minimum: 0, maximum: 240, description: Default 60.}
        after: {type: number, minimum: 0, maximum: 240, description: Default 30.}
    Commitment:
      type: object
      required: [start, end]
      additionalProperties: false
      properties:
        start: {$ref: '#/components/schemas/RequestDateTime'}
        end: {$ref: '#/components/schemas/RequestDateTime'}
        lux: {type: number, minimum: 0, maximum: 100000, description: 'The light during it; default: the habitual light at that time.'}
        label: {type: string, maxLength: 100, examples: [children]}
    ContinueFrom:
      type: object
      required: [plan, worker]
      additionalProperties: false
      description: |
        Rolling re-planning (POST /v1/plans only; `vigil optimize` has no plan store and refuses
        it): the worker starts from the state the earlier plan's worker reached at the plan
        window's start (with a history: at history.start), computed by simulating that worker's
        planned schedule (its own start state, the planned light and sleep) to that instant. The
        instant must lie inside the earlier plan's window or at its end (422 otherwise, naming
        continue_from or history/start). initial_state.source is then "plan" (with a history:
        "history"). The resolved state is stored with the plan, so re-planning it later does not
        need the earlier plan. An unknown, failed or cancelled plan is 422 naming
        continue_from/plan, an unknown worker 422 naming continue_from/worker; a plan still queued
        or running is 409, another owner's plan 404.
      properties:
        plan: {type: string, minLength: 1, maxLength: 128, description: A succeeded plan's id.}
        worker: {type: string, minLength: 1, maxLength: 64, description: A worker id of that plan.}
    PlanRequest:
      type: object
      required: [horizon, workers]
      additionalProperties: false
      description: |
        The plan window is [horizon.start - preparation_days days, horizon.end], at most 92 days
        long; light and sleep are planned over the whole window, the objective counts only the
        horizon. Every date-time must be a whole second; the wall clock runs in the horizon
        start's offset, or in `timezone` when the request names one.
      properties:
        objective:
          type: string
          enum: [shift_alertness, cumulative_alertness]
          default: shift_alertness
        horizon: {$ref: '#/components/schemas/Interval'}
        light:
          type: object
          additionalProperties: false
          description: |
            The tunable light, one value in [min_lux, max_lux] per cell of step_minutes, and the
            rules that make its advice followable (enforced inside the optimizer).
          properties:
            min_lux:
              type: number
              minimum: 0
              maximum: 100000
              default: 10
              description: |
                The darkest light the plan asks for while the worker is awake at home: curtains or
                blinds closed, lights off or one small lamp. Darkness (under 1 lux) cannot be kept up
                for hours while awake; 0 gives the paper's free problem. Light while asleep does not
                reach the clock, so the floor costs nothing there. A light_limit below it (a dark
                bedroom) is the exception that applies. When max_lux is below the default floor, the
                floor follows it; an explicit min_lux above max_lux is a 422, and so is a dim_lux
                below min_lux (the wind-down could not be met).
            max_lux:
              type: number
              minimum: 0
              maximum: 100000
              default: 150
              description: |
                The brightest light the plan asks for off shift: ordinary room light, which a
                worker can reach at home (100-300 lux; a light box gives 2,500-10,000 lux and
                must be asked for).
            step_minutes:
              type: number
              minimum: 1
              maximum: 1440
              default: 15
              description: A whole number of seconds.
            min_block_minutes:
              type: number
              minimum: 1
              maximum: 1440
              description: |
                Default 30. Every bright, dim or avoid-light instruction lasts at least this long (a waking
                stretch shorter than it gets no light advice). At least step_minutes; equal to it
                means no minimum.
            wind_down_minutes:
              type: number
              minimum: 0
              maximum: 360
              description: Default 60. No light above dim_lux this long before each planned main sleep; 0 turns it off.
            dim_lux:
              type: number
              minimum: 0
              maximum: 100000
              description: |
                Default 30 (or min_lux, when that is higher). The ceiling of dim light (avoid light is
                10 lux or less). At least min_lux.
        naps:
          type: boolean
          default: true
          description: May a nap precede a shift besides the main sleep?
        preparation_days: {type: integer, minimum: 0, maximum: 30, default: 0}
        method:
          type: string
          enum: [default, gradient_descent, thorough]
          default: default
          description: >-
            default: the fast multi-start search. gradient_descent: the paper's projected gradient
            descent (slow; the reproduction baseline). thorough: a wider, slower search (every
            sleep structure per free gap, random bang-bang light starts; about 3-7 times the
            default's time), never below the default.
        step_minutes: {type: number, exclusiveMinimum: 0, maximum: 1440, default: 10}
        timezone: {$ref: '#/components/schemas/TimeZone'}
        workplace_light: {$ref: '#/components/schemas/WorkplaceLight'}
        commute_minutes: {$ref: '#/components/schemas/CommuteMinutes'}
        commute_lux:
          type: number
          minimum: 0
          maximum: 100000
          description: Default 100. The light of the commutes (room light getting ready, vehicle and street lighting).
        recovery:
          type: boolean
          description: |
            Default true. With the shift objective, also plan the free days after the last shift back to the
            habitual routine (alertness in the habitual light's hours of those days, while awake,
            is added to what the optimizer maximizes; summary.objective stays the on-shift figure).
        workers:
          type: array
          minItems: 1
          maxItems: 50
          items: {$ref: '#/components/schemas/PlanWorker'}
        callback:
          type: object
          required: [url]
          additionalProperties: false
          description: |
            POST /v1/plans only: where to POST a signed webhook (Standard Webhooks) when the plan
            succeeds, fails or is cancelled. The server must run with `--webhook-secret`, and the
            URL's host must be one `--webhook-allow` permits; otherwise the submission is 422 at
            `/callback/url`. Without it, the API key's default callback applies, if it has one.
          properties:
            url:
              type: string
              format: uri
              maxLength: 2048
              description: An absolute http:// or https:// URL.
              examples: ['https://hooks.example.com/vigil']
    PlanCallbackStatus:
      type: object
      required: [url, state, attempts, last_status, last_error, next_attempt_at]
      description: |
        The plan's webhook: `pending` until it is delivered (a 2xx answer) or has failed for good
        (a refused address or answer, or every retry of the schedule used).
      properties:
        url: {type: string}
        state: {type: string, enum: [pending, delivered, failed]}
        attempts: {type: integer, minimum: 0, description: Attempts started so far.}
        last_status:
          type: [integer, 'null']
          description: The last attempt's HTTP status; null before the first, or when none came.
        last_error:
          type: [string, 'null']
          description: Why the last attempt did not deliver; null otherwise.
        next_attempt_at:
          $ref: '#/components/schemas/DateTimeOrNull'
          description: When the next attempt is due, while pending after the plan finished.
    SwitchCause:
      type: string
      enum: [scheduled, comfort_limit, shift_end, shift_start, window_start, window_end]
    PlannedEpisode:
      type: object
      required: [start, end, kind, onset_cause, wake_cause, onset_drive_mV, wake_drive_mV]
      properties:
        start: {$ref: '#/components/schemas/DateTime'}
        end: {$ref: '#/components/schemas/DateTime'}
        kind: {type: string, enum: [main, nap]}
        onset_cause: {$ref: '#/components/schemas/SwitchCause'}
        wake_cause: {$ref: '#/components/schemas/SwitchCause'}
        onset_drive_mV: {$ref: '#/components/schemas/NumberOrNull'}
        wake_drive_mV: {$ref: '#/components/schemas/NumberOrNull'}
    PlanSummary:
      type: object
      description: Over the horizon (the objective window). A value that is not a number is null.
      required: [objective, cumulative_alertness, shift_alertness, shift_hours, sleep_hours, sleep_episodes]
      properties:
        objective: {$ref: '#/components/schemas/NumberOrNull'}
        cumulative_alertness: {$ref: '#/components/schemas/NumberOrNull'}
        shift_alertness: {$ref: '#/components/schemas/NumberOrNull'}
        shift_hours: {$ref: '#/components/schemas/NumberOrNull'}
        mean_alertness_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        min_alertness_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        hours_below_zero_on_shift: {$ref: '#/components/schemas/NumberOrNull'}
        nwti_hours: {$ref: '#/components/schemas/NumberOrNull'}
        sleep_hours: {$ref: '#/components/schemas/NumberOrNull'}
        nap_hours: {$ref: '#/components/schemas/NumberOrNull'}
        sleep_episodes: {type: integer}
        naps: {type: integer}
        phase_shift_hours: {$ref: '#/components/schemas/NumberOrNull'}
        mean_vas_on_shift:
          $ref: '#/components/schemas/NumberOrNull'
          description: |
            The mean of the trace's predicted VAS (0-100) over its samples inside the shifts and
            the horizon; null without such samples. A model prediction. Present in the plan's
            summary and the spontaneous baseline's.
        mean_sss_on_shift:
          $ref: '#/components/schemas/NumberOrNull'
          description: The same for the predicted SSS (1-7). A model prediction.
        mean_kss_on_shift:
          $ref: '#/components/schemas/NumberOrNull'
          description: The same for the predicted KSS (1-9; Postnova et al. 2018). A model prediction.
    PlanBaseline:
      type: object
      required: [summary, sleep_episodes]
      properties:
        summary: {$ref: '#/components/schemas/PlanSummary'}
        sleep_episodes:
          type: array
          items: {$ref: '#/components/schemas/PlannedEpisode'}
        trace:
          type: object
          description: |
            Only on the spontaneous baseline: what `vigil simulate` gives for its light and sleep
            over the plan window, cut to what a comparison needs (for plots against the plan).
          required: [start, end, step_minutes, alertness, asleep]
          properties:
            start: {$ref: '#/components/schemas/DateTime'}
            end: {$ref: '#/components/schemas/DateTime'}
            step_minutes: {type: number}
            alertness: {type: array, items: {type: number}}
            asleep: {type: array, items: {type: integer, enum: [0, 1]}}
            vas: {type: array, items: {$ref: '#/components/schemas/NumberOrNull'}}
            sss: {type: array, items: {$ref: '#/components/schemas/NumberOrNull'}}
            kss: {type: array, items: {$ref: '#/components/schemas/NumberOrNull'}}
    WorkerPlan:
      type: object
      required: [id, light, sleep_episodes, trace, summary, baselines, shifts, improvement, optimizer, entrainment,
                 initial_state, circadian_markers, advice, predictions_note]
      properties:
        id: {type: string}
        shifts:
          type: array
          description: The worker's shifts, as in the request (times in the plan's clock).
          items: {$ref: '#/components/schemas/Interval'}
        shift_risk:
          type: array
          description: Per-shift fatigue risk of the plan (default thresholds), as in an assessment.
          items: {$ref: '#/components/schemas/ShiftRisk'}
        baseline_shift_risk:
          type: array
          description: The same for the spontaneous baseline.
          items: {$ref: '#/components/schemas/ShiftRisk'}
        predictions_note:
          type: string
          description: Says that `vas`, `sss` and the summaries' `mean_vas_on_shift` / `mean_sss_on_shift` are model predictions.
        light:
          type: array
          description: Contiguous segments covering the plan window (equal neighbors merged).
          items: {$ref: '#/components/schemas/LightSegment'}
        sleep_episodes:
          type: array
          items: {$ref: '#/components/schemas/PlannedEpisode'}
        trace:
          description: |
            Exactly the trace `vigil simulate` returns for the plan's light and sleep over the
            plan window, with the window and the sampling step.
          allOf:
            - $ref: '#/components/schemas/Trace'
            - type: object
              required: [start, end, step_minutes]
              properties:
                start: {$ref: '#/components/schemas/DateTime'}
                end: {$ref: '#/components/schemas/DateTime'}
                step_minutes: {type: number}
        summary: {$ref: '#/components/schemas/PlanSummary'}
        baselines:
          type: object
          required: [spontaneous, periodic_guess, cns]
          properties:
            spontaneous: {$ref: '#/components/schemas/PlanBaseline'}
            periodic_guess: {$ref: '#/components/schemas/PlanBaseline'}
            cns: {$ref: '#/components/schemas/PlanBaseline'}
        improvement:
          type: object
          description: The plan's objective minus each baseline's.
          properties:
            vs_spontaneous: {$ref: '#/components/schemas/NumberOrNull'}
            vs_periodic_guess: {$ref: '#/components/schemas/NumberOrNull'}
            vs_cns: {$ref: '#/components/schemas/NumberOrNull'}
        recovery:
          type: [string, 'null']
          format: date
          description: |
            The first free local calendar day after the last shift whose main sleep (the longest
            ending that day) lies within 1 h of the habitual sleep (the worker entrained to
            habitual_light), onset and wake; null when the horizon ends first.
        optimizer:
          type: object
          required: [method, iterations, evaluations, starts, converged, termination, seconds]
          properties:
            method: {type: string, enum: [default, gradient_descent, thorough]}
            iterations: {type: integer}
            evaluations: {type: integer}
            starts: {type: integer}
            converged: {type: boolean}
            termination: {type: string, enum: [converged, iteration_limit, cancelled]}
            seconds: {type: number}
            structure: {type: string, description: "Which search produced the returned plan: its start (periodic guess, spontaneous sleep, latest sleep; \"+ latest sleep\" when the per-gap pass improved it, \"+ latest sleep, light continued\" when its pass with the evening light continued into the later-freed hours did better, \"+ light by gradient sign\" when the last pass did), structure search (thorough), or spontaneous sleep at the final step; for a plan window over 28 days \"receding horizon, N windows (the first from ...)\", naming the first window's search."}
        entrainment:
          type: object
          properties:
            days: {type: integer}
            residual: {type: number}
            converged: {type: boolean}
        initial_state: {$ref: '#/components/schemas/InitialState'}
        circadian_markers: {$ref: '#/components/schemas/CircadianMarkers'}
        history_trace:
          $ref: '#/components/schemas/HistoryTrace'
          description: Only for a worker with a history.
        history_sleep_episodes: {$ref: '#/components/schemas/HistorySleepEpisodes'}
        history_markers: {$ref: '#/components/schemas/CircadianMarkers'}
        history_initial_state: {$ref: '#/components/schemas/HistoryInitialState'}
        marker_spread: {$ref: '#/components/schemas/MarkerSpread'}
        history_import: {$ref: '#/components/schemas/HistoryImport'}
        advice:
          type: array
          description: |
            What to do when, in the worker's local time (the request's clock), sorted by start: the
            shifts, commutes, commitments, planned sleep and naps, and the plan's light
            instructions. The web page's tables and CSV download and the calendar (`schedule.ics`)
            show this list.
          items: {$ref: '#/components/schemas/Advice'}
        warnings:
          type: array
          description: |
            Present when the plan needs a caveat (the optimizer's budget ran out, the plan is below
            the spontaneous baseline, ...) or the worker's shifts break a roster rule: then with
            `rule` and the shift's `pointer` in the request (`/workers/0/shifts/3`).
          items: {$ref: '#/components/schemas/Warning'}
    Warning:
      type: object
      description: |
        A caveat about a result. Roster warnings (docs/api.md, "Roster warnings") add the rule
        broken and the JSON Pointer of the shift in the request; they never make a request fail.
      required: [detail]
      properties:
        detail: {type: string, description: A sentence for the user; roster warnings give the shift's local times.}
        rule:
          type: string
          enum: [long_duty, short_rest, consecutive_nights]
          description: |
            long_duty: more than 16 h on duty without 8 h off between shifts; short_rest: less than
            11 h between two shifts (EU Working Time Directive 2003/88/EC, art. 3); consecutive_nights:
            more than 4 night shifts in a row.
        pointer: {type: string, description: 'The shift in the request, e.g. `/workers/0/shifts/3`.', examples: [/workers/0/shifts/3]}
        shift:
          $ref: '#/components/schemas/Interval'
          description: Roster warnings only; the shift's start and end, in the result's clock.
    Advice:
      type: object
      required: [kind, start, end, text]
      properties:
        kind:
          type: string
          enum: [shift, commute, commitment, sleep, nap, bright_light, dim_light, avoid_light]
        start: {type: string, format: date-time}
        end: {type: string, format: date-time}
        lux:
          type: number
          description: |
            Light instructions: the level (bright light: the block's mean to aim at; dim and
            avoid light: the most to allow). Commutes and commitments: their fixed light, when
            the request gave it.
        text:
          type: string
          description: |
            One sentence to follow. For light it states the level and names a light box or
            daylight only above 500 lux (room lighting gives about 100-500 lux at the eye, a light
            box about 10,000 lux).
          examples: ['Dim light, at most 30 lux at the eye: a low lamp or night light, no ceiling lights, screens dimmed']
        label: {type: string, description: "A commitment's label, when it has one."}
    PlanResult:
      type: object
      required: [workers, window, request]
      properties:
        workers:
          type: array
          items: {$ref: '#/components/schemas/WorkerPlan'}
        window: {$ref: '#/components/schemas/Interval'}
        request:
          type: object
          description: The request's settings, defaults filled in.
          properties:
            objective: {type: string, enum: [shift_alertness, cumulative_alertness]}
            horizon: {$ref: '#/components/schemas/Interval'}
            preparation_days: {type: integer}
            naps: {type: boolean}
            method: {type: string, enum: [default, gradient_descent, thorough]}
            light:
              type: object
              properties:
                min_lux: {type: number}
                max_lux: {type: number}
                step_minutes: {type: number}
                min_block_minutes: {type: number}
                wind_down_minutes: {type: number}
                dim_lux: {type: number}
            step_minutes: {type: number}
            workplace_light: {$ref: '#/components/schemas/WorkplaceLight'}
            commute_minutes: {$ref: '#/components/schemas/CommuteMinutes'}
            commute_lux: {type: number}
            recovery: {type: boolean}
            timezone:
              $ref: '#/components/schemas/TimeZone'
              description: The request's time zone (present only when the request names one).
    DateTimeOrNull:
      oneOf:
        - $ref: '#/components/schemas/DateTime'
        - type: 'null'
    PlanCreated:
      type: object
      required: [id, status, created_at]
      properties:
        id: {type: string, pattern: '^[0-9a-f]{32}$'}
        status: {$ref: '#/components/schemas/PlanState'}
        created_at: {$ref: '#/components/schemas/DateTime'}
        warnings:
          type: array
          description: |
            Present when the roster breaks a roster rule (docs/api.md, "Roster warnings"): every
            worker's roster warnings, at once, with the worker's id; `pointer` names the shift in
            the body (`/workers/0/shifts/3`, or for a text/csv roster its line, `/csv/line/5`). The
            result repeats them per worker.
          items:
            allOf:
              - $ref: '#/components/schemas/Warning'
              - type: object
                required: [worker]
                properties:
                  worker: {type: string}
    PlanStatus:
      type: object
      required: [id, status, progress, created_at, started_at, finished_at]
      description: Times are UTC. `error` (a Problem) is present when the plan failed.
      properties:
        id: {type: string, pattern: '^[0-9a-f]{32}$'}
        status: {$ref: '#/components/schemas/PlanState'}
        progress:
          type: object
          required: [workers_done, workers_total, workers]
          properties:
            workers_done: {type: integer, minimum: 0}
            workers_total: {type: integer, minimum: 0}
            workers:
              type: array
              items:
                type: object
                required: [id, iteration, objective, days_planned, days_total]
                properties:
                  id: {type: string}
                  iteration: {type: integer, minimum: 0, description: Optimizer iterations so far.}
                  days_planned:
                    type: number
                    minimum: 0
                    description: |
                      Days of the worker's plan window (preparation days included) planned so
                      far: over 28 days, the receding-horizon windows kept so far; up to 28 days
                      (searched whole), the days before the free gap that the optimizer's last
                      per-gap pass is searching (0 before that pass; after it only a light pass and
                      the final pass remain); days_total once the worker is done.
                  days_total: {type: number, minimum: 0, description: "The length of the worker's plan window, preparation included, in days."}
                  objective:
                    $ref: '#/components/schemas/NumberOrNull'
                    description: The best objective so far; null before the first iteration.
        created_at: {$ref: '#/components/schemas/DateTime'}
        started_at: {$ref: '#/components/schemas/DateTimeOrNull'}
        finished_at: {$ref: '#/components/schemas/DateTimeOrNull'}
        error: {$ref: '#/components/schemas/Problem'}
        callback:
          $ref: '#/components/schemas/PlanCallbackStatus'
          description: Present when the plan has a callback (its own or its API key's).
    PlanList:
      type: object
      required: [items, next_cursor]
      properties:
        items:
          type: array
          items: {$ref: '#/components/schemas/PlanStatus'}
        next_cursor:
          type: [string, 'null']
          description: Pass as `cursor` for the next page; null on the last page.
    Health:
      type: object
      required: [status]
      properties:
        status: {type: string, enum: [ok, ready]}
    RiskThresholds:
      type: object
      description: |
        When a shift counts as elevated or high risk (defaults from the KSS's verbal anchors, 7
        "sleepy, but no effort to keep awake", 8 "sleepy, some effort to keep awake"; Akerstedt &
        Gillberg 1990). High: kss_peak >= high_kss_peak or minutes_kss_7_or_more >=
        high_minutes_kss_7_or_more; else elevated: kss_peak >= elevated_kss_peak; else low.
      additionalProperties: false
      properties:
        elevated_kss_peak: {type: number, minimum: 1, maximum: 9, default: 7}
        high_kss_peak: {type: number, minimum: 1, maximum: 9, default: 8}
        high_minutes_kss_7_or_more: {type: number, minimum: 0, maximum: 1440, default: 120}
    AssessmentWorker:
      type: object
      description: |
        A plan's worker (PlanWorker) without continue_from, shifts optional, plus the sleep the
        worker recorded inside the horizon.
      required: [id]
      properties:
        id: {type: string, pattern: '^[A-Za-z0-9._-]{1,64}$'}
        shifts: {type: array, maxItems: 200, items: {$ref: '#/components/schemas/Interval'}}
        habitual_light: {$ref: '#/components/schemas/HabitualLight'}
        tau_hours: {type: number, minimum: 23, maximum: 26}
        light_limits: {type: array, items: {$ref: '#/components/schemas/LightLimit'}}
        history: {$ref: '#/components/schemas/History'}
        workplace_light: {$ref: '#/components/schemas/WorkplaceLight'}
        commute_minutes: {$ref: '#/components/schemas/CommuteMinutes'}
        commute_lux: {type: number, minimum: 0, maximum: 100000}
        commitments: {type: array, items: {$ref: '#/components/schemas/Commitment'}}
        sleep:
          type: array
          maxItems: 400
          description: |
            Recorded sleep inside the horizon. When given the worker sleeps exactly then (no
            spontaneous sleep; commutes are not assumed); never overlapping a shift.
          items: {$ref: '#/components/schemas/Interval'}
    AssessmentRequest:
      type: object
      description: |
        A plan request's roster without the optimization's members (objective, method, naps,
        preparation_days, callback, recovery). Exactly one of workers and alternatives.
      required: [horizon]
      properties:
        horizon:
          type: object
          required: [start, end]
          properties:
            start: {$ref: '#/components/schemas/DateTime'}
            end: {$ref: '#/components/schemas/DateTime'}
        timezone: {$ref: '#/components/schemas/TimeZone'}
        step_minutes: {type: number, exclusiveMinimum: 0, maximum: 1440, default: 10,
                       description: 'trace sampling; the per-shift figures are taken over these samples'}
        light:
          type: object
          description: |
            Bounds on the habitual light (a plan's tunable range): min_lux defaults to 0 here (a
            plan's light floor is advice, not the worker's habit); step_minutes only splits cells.
          properties:
            min_lux: {type: number, default: 0}
            max_lux: {type: number}
            step_minutes: {type: number}
        workplace_light: {$ref: '#/components/schemas/WorkplaceLight'}
        commute_minutes: {$ref: '#/components/schemas/CommuteMinutes'}
        commute_lux: {type: number, minimum: 0, maximum: 100000}
        risk_thresholds: {$ref: '#/components/schemas/RiskThresholds'}
        traces: {type: boolean, default: true, description: 'false: no per-worker trace (the figures stay)'}
        workers: {type: array, minItems: 1, maxItems: 2000, items: {$ref: '#/components/schemas/AssessmentWorker'}}
        alternatives:
          type: array
          minItems: 1
          maxItems: 10
          items:
            type: object
            required: [name, workers]
            additionalProperties: false
            properties:
              name: {type: string, minLength: 1, maxLength: 64}
              workers: {type: array, minItems: 1, items: {$ref: '#/components/schemas/AssessmentWorker'}}
    ShiftRisk:
      type: object
      description: |
        One shift's predicted fatigue risk, over the trace samples t with start <= t < end (a
        shift holding no sample: the sample nearest its midpoint). Model predictions.
      required: [index, start, end, kind, kss_mean, kss_peak, minutes_kss_7_or_more, expected_lapses,
                 alertness_min, risk]
      properties:
        index: {type: integer, description: "the shift's 0-based position in the worker's shifts of the request"}
        start: {$ref: '#/components/schemas/DateTime'}
        end: {$ref: '#/components/schemas/DateTime'}
        kind: {type: string, enum: [day, evening, night]}
        kss_mean: {$ref: '#/components/schemas/NumberOrNull'}
        kss_peak: {$ref: '#/components/schemas/NumberOrNull'}
        minutes_kss_7_or_more: {type: number, description: '(samples with KSS >= 7) x step_minutes'}
        expected_lapses: {type: 'null', description: 'PVT lapses: not predicted (coefficients unavailable)'}
        alertness_min: {$ref: '#/components/schemas/NumberOrNull'}
        risk: {type: string, enum: [low, elevated, high]}
    RiskTotals:
      type: object
      required: [shifts, high_risk_shifts, elevated_risk_shifts, high_risk_shift_hours, minutes_kss_7_or_more,
                 expected_lapses, kss_peak]
      properties:
        shifts: {type: integer}
        high_risk_shifts: {type: integer}
        elevated_risk_shifts: {type: integer}
        high_risk_shift_hours: {type: number, description: 'total length of the high-risk shifts [h]'}
        minutes_kss_7_or_more: {type: number}
        expected_lapses: {type: 'null'}
        kss_peak: {$ref: '#/components/schemas/NumberOrNull'}
    WorkerAssessment:
      type: object
      required: [id, sleep_source, shifts, totals, warnings, sleep_episodes, entrainment, initial_state,
                 circadian_markers]
      properties:
        id: {type: string}
        timezone: {type: string}
        sleep_source: {type: string, enum: [model, recorded]}
        shifts: {type: array, items: {$ref: '#/components/schemas/ShiftRisk'}}
        totals: {$ref: '#/components/schemas/RiskTotals'}
        warnings: {type: array, items: {$ref: '#/components/schemas/Warning'}}
        sleep_episodes: {type: array, items: {$ref: '#/components/schemas/Interval'}}
        entrainment:
          type: object
          properties:
            days: {type: integer}
            residual: {type: number}
            converged: {type: boolean}
        initial_state: {$ref: '#/components/schemas/InitialState'}
        circadian_markers: {$ref: '#/components/schemas/CircadianMarkers'}
        trace:
          description: |
            Absent with "traces": false. A simulation's trace over the horizon (with kss), plus
            start, end, step_minutes and "lapses": null (not predicted).
          allOf:
            - $ref: '#/components/schemas/Trace'
            - type: object
              properties:
                start: {$ref: '#/components/schemas/DateTime'}
                end: {$ref: '#/components/schemas/DateTime'}
                step_minutes: {type: number}
                lapses: {type: 'null'}
    AssessedRoster:
      type: object
      required: [workers, totals, warnings]
      properties:
        workers: {type: array, items: {$ref: '#/components/schemas/WorkerAssessment'}}
        totals: {$ref: '#/components/schemas/RiskTotals'}
        warnings:
          type: array
          description: Every worker's roster warnings, each with its worker's id.
          items: {$ref: '#/components/schemas/Warning'}
    Assessment:
      type: object
      required: [kind, model, risk_thresholds, predictions_note]
      description: With workers, the members of AssessedRoster; with alternatives, alternatives and ranking.
      properties:
        kind: {type: string, enum: [assessment]}
        model: {type: string, enum: [hybrid_pr]}
        risk_thresholds: {$ref: '#/components/schemas/RiskThresholds'}
        workers: {type: array, items: {$ref: '#/components/schemas/WorkerAssessment'}}
        totals: {$ref: '#/components/schemas/RiskTotals'}
        warnings: {type: array, items: {$ref: '#/components/schemas/Warning'}}
        alternatives:
          type: array
          items:
            allOf:
              - $ref: '#/components/schemas/AssessedRoster'
              - type: object
                required: [name]
                properties:
                  name: {type: string}
        ranking:
          type: array
          items:
            type: object
            required: [name, rank, high_risk_shift_hours, expected_lapses, minutes_kss_7_or_more]
            properties:
              name: {type: string}
              rank: {type: integer, minimum: 1}
              high_risk_shift_hours: {type: number}
              expected_lapses: {type: 'null'}
              minutes_kss_7_or_more: {type: number}
        ranking_criterion: {type: string}
        predictions_note: {type: string}
  parameters:
    PlanId:
      name: id
      in: path
      required: true
      description: The plan's id (from POST /v1/plans).
      schema: {type: string, examples: [3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60]}
    WorkerId:
      name: worker
      in: path
      required: true
      description: |
        A worker's id as in the plan request (percent-encoded in the path; compared exactly).
      schema: {type: string, examples: [night-nurse]}
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: |
        The client's key for this submission (1 to 255 visible ASCII characters; 400 otherwise):
        retries with the same key and body return the original plan.
      schema: {type: string, minLength: 1, maxLength: 255, examples: [roster-2026-03-week-10]}
    XRequestId:
      name: X-Request-Id
      in: header
      required: false
      description: |
        The client's id for the request; echoed in the response and logged. Any length is taken:
        characters other than letters, digits and `. _ : @ / + = -` are removed and the first 128
        of the rest kept (the response's `X-Request-Id` says what was kept).
      schema: {type: string}
    IfNoneMatch:
      name: If-None-Match
      in: header
      required: false
      description: ETags of representations the client has (or `*`); 304 when one still holds.
      schema: {type: string, examples: ['W/"7"']}
  headers:
    XRequestId:
      description: The request's id (the client's X-Request-Id, sanitised, or a generated one).
      schema: {type: string, pattern: '^[A-Za-z0-9._:@/+=-]{1,128}$'}
    RetryAfter:
      description: Seconds to wait before retrying.
      schema: {type: integer, minimum: 1}
    ETag:
      description: |
        The representation's validator, for `If-None-Match`: strong (`"<16 hex digits>"`, a hash
        of the body) on a finished plan's result, plot and calendar; weak (`W/"<version>"`) on the
        status document.
      schema: {type: string, examples: ['"8c3f0a5d2e7b9141"', 'W/"7"']}
    CacheControl:
      description: |
        `private, max-age=31536000, immutable` on a finished plan's result, plot and calendar
        (private: with API keys they are their owner's); `no-cache` on the status document.
      schema: {type: string}
    Vary:
      description: |
        The request headers the answer depends on: `Accept` where the operation negotiates its
        media type, `Authorization` when the server has API keys.
      schema: {type: string, examples: [Authorization]}
    RateLimitPolicy:
      description: |
        Only with `--rate-limit`, on every answer to a /v1 path (refusals included): the token
        bucket as a quota policy, `"default";q=<burst>;w=<seconds to
        refill it>`.
      schema: {type: string, examples: ['"default";q=600;w=60']}
    RateLimit:
      description: |
        Only with `--rate-limit`: the bucket after this request, `"default";r=<requests left>;t=<seconds
        until it is full again>`.
      schema: {type: string, examples: ['"default";r=599;t=1']}
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        Only when the server runs with `--api-keys FILE`: every /v1 request then needs
        `Authorization: Bearer <key>` (else 401 with `WWW-Authenticate: Bearer`), and a key sees only
        the plans submitted with a key of the same name (404 for the others'; lists are filtered).
        Without `--api-keys` no authentication is asked for.
  responses:
    NotModified:
      description: The representation the `If-None-Match` names still holds; no body.
      headers:
        ETag: {$ref: '#/components/headers/ETag'}
        Cache-Control: {$ref: '#/components/headers/CacheControl'}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
    RateLimited:
      description: |
        Only with `--rate-limit`: this API key (this client address, without keys) has no request
        left for now (problem type `rate-limited`).
      headers:
        Retry-After: {$ref: '#/components/headers/RetryAfter'}
        RateLimit-Policy: {$ref: '#/components/headers/RateLimitPolicy'}
        RateLimit: {$ref: '#/components/headers/RateLimit'}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            limited:
              value:
                type: https://vigil.dev/problems/rate-limited
                title: Too many requests
                status: 429
                detail: too many requests; retry after 1 s (RateLimit-Policy gives the limit)
                errors: [{pointer: '', detail: too many requests; retry after 1 s (RateLimit-Policy gives the limit)}]
    Unauthorized:
      description: API keys are on (`--api-keys`) and the request has no valid Bearer key in `Authorization`.
      headers:
        WWW-Authenticate:
          description: The scheme to use, `Bearer realm="vigil"` (with `error="invalid_token"` for a wrong key).
          schema: {type: string}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    BadRequest:
      description: The request is not valid HTTP/1.1 (the connection is closed after this answer).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    MalformedJson:
      description: The body is not JSON.
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            truncated:
              value:
                type: https://vigil.dev/problems/malformed-json
                title: Malformed JSON
                status: 400
                detail: 'syntax error while parsing object - unexpected end of input; expected string literal at byte 1'
                errors:
                  - {pointer: '', detail: 'syntax error while parsing object - unexpected end of input; expected string literal at byte 1'}
    InvalidRequest:
      description: The JSON is well formed but a field is missing, mistyped or out of range (each named by a JSON Pointer).
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            shiftEnd:
              value:
                type: https://vigil.dev/problems/invalid-request
                title: Invalid request
                status: 422
                detail: '/workers/0/shifts/1/end: must be after /workers/0/shifts/1/start'
                errors:
                  - {pointer: /workers/0/shifts/1/end, detail: must be after /workers/0/shifts/1/start}
    InvalidParameter:
      description: A query parameter is malformed or out of range (named by `parameter`).
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            limit:
              value:
                type: https://vigil.dev/problems/invalid-parameter
                title: Invalid query parameter
                status: 400
                detail: 'limit: must be a whole number from 1 to 1000, not "0"'
                errors:
                  - {pointer: '', parameter: limit, detail: 'must be a whole number from 1 to 1000, not "0"'}
    NotAcceptable:
      description: The `Accept` header allows none of the media types the operation answers with.
      headers:
        Vary: {$ref: '#/components/headers/Vary'}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            html:
              value:
                type: https://vigil.dev/problems/not-acceptable
                title: Not acceptable
                status: 406
                detail: 'this resource is available as application/json, image/svg+xml; the Accept header (text/html) allows none of them'
                errors:
                  - {pointer: '', detail: 'this resource is available as application/json, image/svg+xml; the Accept header (text/html) allows none of them'}
    PlanOrWorkerNotFound:
      description: |
        No plan has this id (`plan-not-found`), or the plan has no worker with this id
        (`worker-not-found`, also while the plan is unfinished).
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            worker:
              value:
                type: https://vigil.dev/problems/worker-not-found
                title: Worker not found
                status: 404
                detail: 'plan 3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60 has no worker "night-nurse-2"'
                errors:
                  - {pointer: '', detail: 'plan 3f2a9c4e8b1d4f6a9e7c5b3a1d2e4f60 has no worker "night-nurse-2"'}
    PlanNotSucceeded:
      description: |
        The plan has not succeeded (`plan-not-succeeded`): it is queued or running (then with
        `Retry-After`), or it failed or was cancelled.
      headers:
        Retry-After:
          description: Present while the plan is queued or running.
          schema: {type: integer, minimum: 1}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    PlanRiskNotAvailable:
      description: |
        The plan has not succeeded (`plan-not-succeeded`; with `Retry-After` while it is queued or
        running), or its result has no per-shift risk (`risk-not-available`: planned by a vigil
        that did not compute it; submit the roster again).
      headers:
        Retry-After:
          description: Present while the plan is queued or running.
          schema: {type: integer, minimum: 1}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    PlanNotFound:
      description: No plan has this id.
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    PayloadTooLarge:
      description: The request body exceeds the server's body limit.
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    UnsupportedMediaType:
      description: |
        The request body is not of a media type the operation takes (`application/json`; for
        `POST /v1/plans` also `text/csv`; for `POST /v1/histories` `text/csv`), or its `charset` is
        not UTF-8.
      headers:
        Accept-Post:
          description: The media types the operation takes, comma-separated.
          schema: {type: string, examples: [application/json, 'application/json, text/csv', text/csv]}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    QueueFull:
      description: >-
        The plan queue is full (or the server is busy or shutting down, or its plan store cannot be
        reached); retry later.
      headers:
        Retry-After: {$ref: '#/components/headers/RetryAfter'}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    StoreUnavailable:
      description: The plan store cannot be reached (`service-unavailable`); retry later.
      headers:
        Retry-After: {$ref: '#/components/headers/RetryAfter'}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    ServerBusy:
      description: Too many requests are being processed; retry later.
      headers:
        Retry-After: {$ref: '#/components/headers/RetryAfter'}
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    InternalError:
      description: An unexpected error; the log line with the response's X-Request-Id tells more.
      headers:
        X-Request-Id: {$ref: '#/components/headers/XRequestId'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
