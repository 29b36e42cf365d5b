openapi: 3.1.0
info:
  title: vigil
  version: 0.1.0
  summary: Light and sleep schedules for shift workers from a physiology-based alertness model.
  description: |
    vigil simulates the hybrid Phillips-Robinson model (and, for comparison, the full PR and the
    three-process models) of the circadian clock and sleep pressure. This document describes the
    v1 JSON contract. Today it is served by the command line (`vigil simulate FILE|-` prints
    exactly the `SimulationResult` below, and prints a `Problem` on standard error with exit code
    2 for invalid input); the HTTP server that serves the same documents is in progress.
servers:
  - url: http://127.0.0.1:8080
paths:
  /v1/simulations:
    post:
      operationId: simulate
      summary: Simulate one worker over a horizon (synchronous).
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
      responses:
        '200':
          description: The simulated traces, sleep episodes and summary.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SimulationResult'}
        '400':
          description: The body is not JSON.
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '422':
          description: The JSON is well formed but a field is missing, mistyped or out of range.
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '500':
          description: The numerical solver failed.
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
components:
  schemas:
    DateTime:
      type: string
      format: date-time
      description: ISO-8601 with an explicit offset, e.g. 2026-03-02T08:00:00+01:00.
    ClockTime:
      type: string
      pattern: '^([01][0-9]|2[0-4]):[0-5][0-9]$'
    Interval:
      type: object
      required: [start, end]
      properties:
        start: {$ref: '#/components/schemas/DateTime'}
        end: {$ref: '#/components/schemas/DateTime'}
    SleepEpisode:
      type: object
      required: [start, end]
      description: Extra members (such as "kind", which plans return) are accepted and ignored.
      properties:
        start: {$ref: '#/components/schemas/DateTime'}
        end: {$ref: '#/components/schemas/DateTime'}
      additionalProperties: true
    LightSegment:
      type: object
      required: [start, end, lux]
      additionalProperties: false
      properties:
        start: {$ref: '#/components/schemas/DateTime'}
        end: {$ref: '#/components/schemas/DateTime'}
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
        time: {$ref: '#/components/schemas/DateTime'}
        value: {type: number}
        sd: {type: number, exclusiveMinimum: 0, default: 1}
    SimulationRequest:
      type: object
      required: [start, end]
      additionalProperties: false
      properties:
        model:
          type: string
          enum: [hybrid_pr, full_pr, three_process]
          default: hybrid_pr
        start: {$ref: '#/components/schemas/DateTime'}
        end:
          $ref: '#/components/schemas/DateTime'
          description: After start; the horizon is at most 60 days.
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
    SimulationResult:
      type: object
      required: [model, start, end, step_minutes, trace, sleep_episodes, summary, entrainment]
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
          properties:
            days: {type: integer}
            residual: {type: number}
            converged: {type: boolean}
        calibration:
          type: object
          properties:
            theta1: {type: number}
            theta2: {type: number}
            nmse: {type: number, description: "the paper's weighted sum of squared residuals"}
            'n': {type: integer}
        predictions_note: {type: string}
        warnings:
          type: array
          description: |
            Present when a result needs a caveat, e.g. the habitual light does not entrain the
            worker's tau_hours (no periodic start state exists; entrainment.converged is false).
          items: {type: string}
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
              pointer: {type: string, description: RFC 6901 JSON Pointer into the request}
              detail: {type: string}
