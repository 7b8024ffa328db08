openapi: 3.1.0
info:
  title: potholed
  version: 0.2.0
  summary: Pothole-induced tyre forces of linear vehicle models, in closed form.
  description: |
    potholed computes the dynamic contact (tyre) forces that a linear vehicle
    model is left with after it has crossed a pothole, a bump or a sampled
    road profile, without a time-domain simulation. It implements A.V.
    Pesterev, L.A. Bergman and C.A. Tan, "A novel approach to the
    calculation of pothole-induced contact forces in MDOF vehicle models",
    Journal of Sound and Vibration (2003); `docs/model.md` fixes every convention
    the paper leaves open. The command line `potholed compute` prints the
    same documents as `POST /coefficients`, without `cache`.

    **Damped vehicles.** Every vehicle model takes optional dampers (N s/m;
    `damping_method` `exact` or `modal`, docs/model.md section 6). Without
    damping, or with zero damping everywhere, everything is as for the
    undamped vehicle, byte for byte. With damping the harmonics are
    decaying harmonics (`DampedHarmonic`), one per conjugate pair of
    state-space eigenvalues (or per real eigenvalue), and the vehicle
    document lists those eigenvalues (`damped_modes`) beside the undamped
    `modes`. `POST /simulate` (and `potholed simulate`) gives the contact
    forces in time, during and after the passage, damped or not.

    Units are SI throughout: kg, kg m^2, N/m, m, m/s, s, Hz, N; angles in
    radians. Every number in a response is finite and is printed with 17
    significant digits.

    **Strict documents.** Unknown members are refused (422
    `invalid-request`), so a misspelt member is never silently ignored;
    every request schema here says `additionalProperties: false`. The
    response schemas are just as strict, so that a contract check catches
    a missing or an extra member.

    **Limits.** The limits below are the defaults of the daemon; each is
    configurable (flag and `POTHOLED_*` variable, see `potholed --help`),
    which is why they are written in descriptions and not as `maximum` or
    `maxItems`. Every limit is checked before any work is done, and an
    exceeded one is a 422 `limit-exceeded` (413 `body-too-large` for the
    body).

    | limit | default |
    |---|---|
    | degrees of freedom of a vehicle (`--max-dofs`) | 200 |
    | contacts (axles) of a vehicle (`--max-contacts`) | 64 |
    | points of one curve grid (`--max-points`) | 100000 |
    | samples of one profile (`--max-profile-points`) | 100000 |
    | irregularities in one request (`--max-irregularities`) | 1000 |
    | numbers in all curves of one response (`--max-curve-values`) | 2000000 |
    | estimated cost of one request, complex exponentials (`--max-work`) | 5e6 |
    | bytes of the request body (`--max-body-bytes`) | 1048576 |
    | numbers in the forces of one time history (samples x contacts) | 1000000 (fixed) |

    The work estimate counts, for a damped vehicle, up to 2n decaying modes
    in place of n, and (2n)^3 for its exact decomposition when the request
    carries the vehicle (`POST /vehicles` too); for `POST /simulate`,
    (samples + 2 x contacts x road pieces) x modes x (2 + contacts) +
    samples x contacts^2.

    At these defaults the costliest request admitted takes about half a
    second of one core (measured at 0.44 s; `bench/worst-case.py`), so one
    request is bounded by 1 s of one core; a request whose estimate
    exceeds a limit is refused with 422 before anything is computed.

    **Connections.** A connection past `--connection-limit` or
    `--per-ip-connection-limit` is closed at once, unanswered. A request
    whose header and body have not arrived within `--timeout` seconds
    (default 30) of its start is cut off, however slowly it trickles.
    libmicrohttpd answers some malformed requests itself, before any
    route, with a short HTML page and `Connection: close`: 400 (no request
    line, a bad `Content-Length`, bad chunked encoding, no `Host` in
    HTTP/1.1), 413 (a `Content-Length` or chunk size past 64 bits), 414
    and 431 (a target or header beyond its 32 kB of connection memory)
    and 505 (a version other than HTTP/1.x, such as the HTTP/2 preface).

    **Errors.** Every refusal is an RFC 9457 problem document
    (`application/problem+json`, schema `Problem`). Its `type` is one of
    the relative URIs of `include/potholed/error.h`:

    | status | type | title |
    |---|---|---|
    | 400 | `/problems/malformed-json` | Malformed JSON (the detail gives line and column; duplicate keys, invalid UTF-8, nesting too deep) |
    | 400 | `/problems/bad-request` | Bad request (the body could not be read, or a gzip body is corrupt or truncated) |
    | 401 | `/problems/unauthorized` | Unauthorized (a protected operation without the right bearer token, when the daemon has one) |
    | 404 | `/problems/not-found` | Not found (no such path) |
    | 404 | `/problems/unknown-vehicle` | Vehicle not in the cache |
    | 406 | `/problems/not-acceptable` | Not acceptable (an `Accept` that takes neither `application/json` nor `text/csv`, on `POST /coefficients`; for a batch, one that does not take `application/x-ndjson`) |
    | 413 | `/problems/body-too-large` | Request body too large (as sent, or decoded from gzip) |
    | 405 | `/problems/method-not-allowed` | Method not allowed (with `Allow`; also `CONNECT` on any target) |
    | 415 | `/problems/unsupported-media-type` | Unsupported media type (a POST body must be `application/json`, with no charset or `charset=utf-8`, or a batch of `application/x-ndjson` on the four compute routes; a body with a `Content-Encoding` other than `gzip` or `identity` is refused on any route, with `Accept-Encoding: gzip`) |
    | 422 | `/problems/invalid-request` | Invalid request (wrong type, unknown or missing member, non-finite or out-of-range number) |
    | 422 | `/problems/not-symmetric` | Matrix is not symmetric |
    | 422 | `/problems/mass-not-positive-definite` | Mass matrix is not positive definite |
    | 422 | `/problems/stiffness-not-positive-definite` | Supported stiffness is not positive definite (a mechanism, or a vehicle not resting on the ground) |
    | 422 | `/problems/dimension-mismatch` | Dimensions disagree |
    | 422 | `/problems/limit-exceeded` | Request exceeds a limit (also: a result that would overflow double precision) |
    | 422 | `/problems/ill-conditioned` | Damped modes are ill-conditioned (a mode damped so near critically that its eigenvectors are nearly parallel; condition number above 1e5) |
    | 503 | `/problems/draining` | Service is shutting down |
    | 503 | `/problems/overloaded` | Service is overloaded (with `Retry-After: 1`: every compute worker busy and `--queue-limit` waiting, `--max-pending-bytes` of answers held, or, on a new connection of any path, `--connection-limit` or `--per-ip-connection-limit` reached, or a batch past `--max-batches`; retry later or elsewhere) |
    | 500 | `/problems/no-convergence` | Eigensolver did not converge |
    | 500 | `/problems/out-of-memory` | Out of memory |
    | 500 | `/problems/internal-error` | Internal error |

    **Routing.** An unknown path is 404 `not-found` whatever the method
    (`x-unknown-path-responses` below, which `tools/contract-check.mjs`
    honours); a known path asked with a method it does not answer is 405
    `method-not-allowed` with `Allow`. Every `GET` also answers `HEAD`
    (the same status and headers, no body). `OPTIONS` on every path is a
    204 CORS preflight; `OPTIONS *` is 204 with `Allow: GET, HEAD, POST,
    OPTIONS`, the methods of the server. `CONNECT` is 405 with that
    `Allow`: the server opens no tunnels.

    **Content negotiation.** `POST /coefficients` answers JSON or CSV by
    the request's `Accept` (RFC 9110 section 12.5.1): the highest `q`
    wins, then the more specific media range (`text/csv, */*` is CSV),
    then JSON. No `Accept`, `*/*`, or an `Accept` with no element that
    parses, is JSON. An `Accept` that takes neither (`application/xml`, or
    `text/csv;q=0, application/json;q=0`) is 406 `not-acceptable`; RFC
    9110 would let the server ignore it, but a pipeline that asked for a
    type it can parse is better told than handed another. Errors are
    `application/problem+json` whatever `Accept` says. The other routes
    have one representation each and do not read `Accept`.

    **Batches.** `POST /coefficients`, `/simulate`, `/bridges` and
    `/studies` also take `Content-Type: application/x-ndjson`: one request
    document a line (schema `NdjsonBatch`). The answer is 200
    `application/x-ndjson` (schema `NdjsonAnswers`), chunked over HTTP/1.1
    (until the close over HTTP/1.0), with `Connection: close`: one line a
    request line in input order, each the document its single request gets,
    or its problem document, with `"line": N` first. A bad line is a problem
    line, never an error of the whole answer. `--max-body-bytes` bounds
    each line (a longer one is a 413 line and the batch goes on);
    `--max-batch-lines` (default 1000000) the lines (the line past it is a
    413 line and the batch ends there); `--max-batches` (default 8) the
    batches running at once (past it, 503 `overloaded` with `Retry-After`).
    Refusals of the whole batch (401, 406, 415, 503) come before any line.
    A client that takes nothing of its answer for `--timeout` seconds is
    cut off: an answer without its final chunk failed after its last
    complete line.

    **CSV** (`text/csv; charset=utf-8; header=present`, RFC 4180, CRLF
    line ends) is one table, a row per point. The header names each column
    by quantity, harmonic, contact and unit, harmonics and contacts counted
    from 1 (`h1` is `harmonics[0]`): `sweep, b_over_v [s], speed [m/s],
    phi hH [1]` for each harmonic, then `alpha hH cP [N]` and
    `coefficient hH cP [N]` for each harmonic and contact. The first row
    (sweep `point`) is the request's own (b/v, v) with the values of
    `harmonics`; then one row per point of the b/v curves (sweep
    `b_over_v`) and of the speed curves (sweep `speed`). b is the
    irregularity's width, or the overall extent of a sequence. A cell the
    JSON document has no value for (phi along the speed curves, alpha
    along b/v, phi and alpha of a sequence) is empty; every other number is
    written exactly as the JSON writes it.

    **The dashboard.** `GET /` is a page that drives this API from a
    browser: its script, style and icon are under `/assets/`, with a hash
    of their content in their names, and nothing is fetched from any other
    origin. The page is revalidated (`Cache-Control: no-cache`, `ETag`,
    304 to a matching `If-None-Match`); the files are cached for a year.
    The page runs under a `Content-Security-Policy` that allows this
    origin only and no inline script or style. Both routes are open when
    the daemon has a bearer token: the page asks for the token itself.

    **CORS.** When the daemon is started with `--cors-origin` and a
    request's `Origin` is allowed, the preflight (`OPTIONS`) carries
    `Access-Control-Allow-Origin`, `-Methods`, `-Headers` (`Content-Type,
    Authorization`) and `-Max-Age`; `Allow` is always there.

    **Authentication.** Off by default. A daemon started with
    `--auth-token-file` requires `Authorization: Bearer <token>` (RFC 6750;
    the scheme in any case) on the operations that carry the `bearerAuth`
    security requirement: `POST /coefficients`, `POST /simulate`,
    `POST /vehicles`, `GET /vehicles/{id}` and `GET /openapi.yaml` (and
    their `HEAD`).
    `/livez`, `/readyz`, `/metrics`, the dashboard (`/` and `/assets/`) and
    every `OPTIONS` preflight stay open.
    Without the token, or with a wrong one, they answer 401 `unauthorized`
    with `WWW-Authenticate: Bearer realm="potholed"`, plus
    `error="invalid_token"` when a bearer credential was sent and refused.
    Routing comes first: an unknown path is still 404, a wrong method still
    405. The daemon speaks plain HTTP: run it behind a TLS-terminating proxy
    whenever the token crosses a network (SECURITY.md).
servers:
  - url: http://127.0.0.1:8080
    description: the daemon's default bind address and port (`--bind`, `--port`)
security: []
tags:
  - name: compute
    description: Fourier coefficients of the contact forces after the passage.
  - name: vehicles
    description: The vehicle cache, keyed by the content hash of the built model.
  - name: operations
    description: Health, readiness, metrics and this document.
  - name: dashboard
    description: The page that drives this API from a browser, and its files.

# Not an OpenAPI member: what any path not under `paths` answers, with any
# method. tools/contract-check.mjs validates such responses against it.
x-unknown-path-responses:
  '404':
    description: No such path.
    content:
      application/problem+json:
        schema:
          allOf:
            - $ref: '#/components/schemas/Problem'
            - properties:
                type:
                  const: /problems/not-found
                status:
                  const: 404

paths:
  /coefficients:
    post:
      operationId: computeCoefficients
      security:
        - bearerAuth: []
      tags: [compute]
      summary: Compute the contact-force coefficients of one passage
      description: |
        Decomposes the vehicle (or takes the decomposition of a cached
        vehicle named by `vehicle_id`) and returns the harmonics of the
        dynamic contact forces after the vehicle has passed the
        irregularity, with optional curves against b/v and against speed.
        The decomposition is cached under the vehicle's `vehicle_id`;
        `cache` says whether it was found there.
      parameters:
        - $ref: '#/components/parameters/ContentEncoding'
        - $ref: '#/components/parameters/AcceptEncoding'
      requestBody:
        required: true
        content:
          application/x-ndjson:
            schema:
              $ref: '#/components/schemas/NdjsonBatch'
          application/json:
            schema:
              $ref: '#/components/schemas/ComputeRequest'
            examples:
              quarter-car:
                summary: The paper's Fig. 2(a) quarter car over a 1 cm, 1.2 m cosine pothole at 20 m/s
                value:
                  vehicle:
                    model: quarter_car
                    sprung_mass: 36000
                    unsprung_mass: 4000
                    suspension_stiffness: 8.0e+6
                    tire_stiffness: 2.4e+7
                  irregularity:
                    shape: cosine
                    depth: 0.01
                    width: 1.2
                  speed: 20
              tractor-semitrailer:
                summary: VBI-2D's 5-axle tractor and semitrailer (articulated) over a 1 cm, 0.6 m cosine pothole at 20 m/s
                value:
                  vehicle:
                    model: "articulated"
                    tractor:
                      mass: 4500
                      pitch_inertia: 4604
                    trailer:
                      mass: 31450
                      pitch_inertia: 16302
                    kingpin:
                      tractor_position: -2.15
                      trailer_position: 6.15
                    axles:
                      - body: "tractor"
                        position: 0.5
                        unsprung_mass: 700
                        suspension_stiffness: 400000.0
                        tire_stiffness: 1750000.0
                      - body: "tractor"
                        position: -2.5
                        unsprung_mass: 1100
                        suspension_stiffness: 1000000.0
                        tire_stiffness: 3500000.0
                      - body: "trailer"
                        position: -1.8
                        unsprung_mass: 750
                        suspension_stiffness: 750000.0
                        tire_stiffness: 3500000.0
                      - body: "trailer"
                        position: -2.9
                        unsprung_mass: 750
                        suspension_stiffness: 750000.0
                        tire_stiffness: 3500000.0
                      - body: "trailer"
                        position: -4.0
                        unsprung_mass: 750
                        suspension_stiffness: 750000.0
                        tire_stiffness: 3500000.0
                  irregularity:
                    shape: "cosine"
                    depth: 0.01
                    width: 0.6
                  speed: 20
              cached-vehicle:
                summary: The same passage, naming the cached vehicle
                value:
                  vehicle_id: 9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987
                  irregularity:
                    shape: cosine
                    depth: 0.01
                    width: 1.2
                  speed: 20
                  curves:
                    speed:
                      min: 10
                      max: 30
                      points: 3
      responses:
        '200':
          description: The coefficients of the passage, as JSON or, when `Accept` prefers it, as CSV (see **CSV** above). A batch (a body of `application/x-ndjson`) is answered `application/x-ndjson`, one such document (or problem document) a line (see **Batches** above).
          headers:
            Vary:
              $ref: '#/components/headers/VaryAccept'
            Content-Encoding:
              $ref: '#/components/headers/ContentEncoding'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ComputeResponse'
              examples:
                quarter-car:
                  summary: The response to the quarter-car example
                  value: {"vehicle_id":"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987","dofs":2,"contacts":1,"contact_positions":[0.0],"modes":[{"frequency_hz":2.0474349837805916,"modal_mass":34042.199708009415,"modal_stiffness":5633750.2607058855,"scaling":[1.0537142561516399],"shape":[0.96892659209833554,0.24734845688765872]},{"frequency_hz":14.285633759783408,"modal_mass":4025.7248202924761,"modal_stiffness":32434174.267595991,"scaling":[0.73966277220166476],"shape":[-0.028353141521529936,0.99959796886841457]}],"lemma_residual":1.5522042910257976e-16,"statically_determinate":true,"static_contact_forces":[392266.0],"speed":20.0,"reference_time":0.059999999999999998,"harmonics":[{"frequency_hz":2.0474349837805916,"modes":[0],"gamma":0.12284609902683549,"phi":0.38219082675576543,"alpha":[62552.30286231247],"coefficients":[23906.916346424234],"phase":[1.9567287290197672],"envelope":[23906.916346424234]},{"frequency_hz":14.285633759783408,"modes":[1],"gamma":0.85713802558700447,"phi":1.6354084299507154,"alpha":[177447.69713768759],"coefficients":[290199.45977431571],"phase":[-2.0196104560880968],"envelope":[290199.45977431571]}],"peak_bound":[314106.37612073997],"rms":[205897.14313523099],"warnings":[],"cache":"miss"}
            application/x-ndjson:
              schema:
                $ref: '#/components/schemas/NdjsonAnswers'
              x-ndjson-line-schema:
                oneOf:
                  - $ref: '#/components/schemas/ComputeResponse'
                  - $ref: '#/components/schemas/Problem'
            text/csv; charset=utf-8; header=present:
              schema:
                type: string
                description: The RFC 4180 table described under **CSV** above.
              examples:
                quarter-car:
                  summary: The quarter-car example without curves
                  value: "sweep,b_over_v [s],speed [m/s],phi h1 [1],phi h2 [1],alpha h1 c1 [N],alpha h2 c1 [N],coefficient h1 c1 [N],coefficient h2 c1 [N]\r\npoint,0.06,20.0,0.38219082675576543,1.6354084299507154,62552.30286231247,177447.6971376876,23906.916346424234,290199.4597743157\r\n"
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/UnknownVehicle'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '413':
          $ref: '#/components/responses/BodyTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Overloaded'
    options:
      operationId: preflightCoefficients
      tags: [compute]
      summary: CORS preflight of /coefficients
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /simulate:
    post:
      operationId: simulate
      security:
        - bearerAuth: []
      tags: [compute]
      summary: The contact forces in time, during and after the passage
      description: |
        The dynamic contact forces F_c(t) at t_i = i / sample_rate, from
        the leading contact reaching the irregularity (t = 0) to
        `duration`, for a damped or an undamped vehicle. They are computed
        from the exact state transition of the vehicle's decaying modes for
        the road's pieces (linear for a profile segment, a sinusoid for a
        cosine or half sine: closed forms), so there is no time-stepping
        error; after `reference_time` they are the sum of the harmonics of
        `POST /coefficients`. At most 1000000 numbers (samples x contacts;
        422 `limit-exceeded` beyond). The vehicle may be named by the
        `vehicle_id` of a cached one; its decomposition is cached as for
        `POST /coefficients`.
      parameters:
        - $ref: '#/components/parameters/ContentEncoding'
        - $ref: '#/components/parameters/AcceptEncoding'
      requestBody:
        required: true
        content:
          application/x-ndjson:
            schema:
              $ref: '#/components/schemas/NdjsonBatch'
          application/json:
            schema:
              $ref: '#/components/schemas/SimulateRequest'
            examples:
              damped-quarter-car:
                summary: The paper's quarter car with dampers over the 1 cm, 1.2 m cosine pothole at 20 m/s, 50 ms at 100 Hz
                value:
                  vehicle:
                    model: quarter_car
                    sprung_mass: 36000
                    unsprung_mass: 4000
                    suspension_stiffness: 8.0e+6
                    tire_stiffness: 2.4e+7
                    suspension_damping: 3.0e+5
                    tire_damping: 2.0e+4
                  irregularity:
                    shape: cosine
                    depth: 0.01
                    width: 1.2
                  speed: 20
                  duration: 0.05
                  sample_rate: 100
      responses:
        '200':
          description: The time history, as JSON or, when `Accept` prefers it, as CSV (a header row `time [s],dynamic load c1 [N],..`, or `total load c1 [N]` with `loads` `total`, then one row a sample). A batch (a body of `application/x-ndjson`) is answered `application/x-ndjson`, one such document (or problem document) a line (see **Batches** above).
          headers:
            Vary:
              $ref: '#/components/headers/VaryAccept'
            Content-Encoding:
              $ref: '#/components/headers/ContentEncoding'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulateResponse'
              examples:
                damped-quarter-car:
                  summary: The response to the example
                  value: {"vehicle_id":"4131783d10dc4b412bf210e826873ca5aa1a356b6ef1ff08e0a81ae191645bd1","contacts":1,"speed":20.0,"duration":0.05,"sample_rate":100.0,"reference_time":0.06,"time":[0.0,0.01,0.02,0.03,0.04,0.05],"loads":"dynamic","contact_forces":[[0.0,64575.38569880579,149694.9427467596,126850.02308145302,-11394.485865521798,-138472.23721223354]],"peak_force":[149694.9427467596],"peak_time":[0.02],"warnings":[],"cache":"miss"}
            application/x-ndjson:
              schema:
                $ref: '#/components/schemas/NdjsonAnswers'
              x-ndjson-line-schema:
                oneOf:
                  - $ref: '#/components/schemas/SimulateResponse'
                  - $ref: '#/components/schemas/Problem'
            text/csv; charset=utf-8; header=present:
              schema:
                type: string
                description: An RFC 4180 table, one row a sample, the numbers as in the JSON answer.
              examples:
                damped-quarter-car:
                  summary: The example's time history as CSV
                  value: "time [s],dynamic load c1 [N]\r\n0.0,0.0\r\n0.01,64575.38569880579\r\n"
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/UnknownVehicle'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '413':
          $ref: '#/components/responses/BodyTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Overloaded'
    options:
      operationId: preflightSimulate
      tags: [compute]
      summary: CORS preflight of /simulate
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /bridges:
    post:
      operationId: crossBridge
      security:
        - bearerAuth: []
      tags: [compute]
      summary: The midspan deflection of a span crossed after the irregularity, and its dynamic increment
      description: |
        A simply supported Euler-Bernoulli span (docs/api.md, "POST /bridges";
        MATH.md section 8) crossed by the vehicle after, or over, the
        irregularity: its midspan deflection (downward positive), the
        quasi-static deflection of the static loads, the dynamic increment
        DI = (delta_dyn - delta_static) / delta_static, and the same for a
        smooth road, for the bridge forced by the loads on the rigid road
        (`uncoupled`, in closed form), for the vehicle and the deck
        integrated together (`coupled`), or both; the vehicle harmonics
        near each bridge frequency (`resonances`, the coefficients of
        `POST /coefficients` at the request's speed); optionally the
        histories and the DI against speed and against the span's
        position. The vehicle needs its static loads (every built-in
        model; a `matrices` vehicle with `gravity_dofs`, else 422). The
        work of every crossing (the curves' points included) counts
        against `--max-work` before any is computed, and bounds the
        coupled integration's steps (422 `limit-exceeded`). The vehicle may
        be named by the `vehicle_id` of a cached one; its decomposition is
        cached as for `POST /coefficients`. A bridge is always computed in
        the compute pool.
      parameters:
        - $ref: '#/components/parameters/ContentEncoding'
        - $ref: '#/components/parameters/AcceptEncoding'
      requestBody:
        required: true
        content:
          application/x-ndjson:
            schema:
              $ref: '#/components/schemas/NdjsonBatch'
          application/json:
            schema:
              $ref: '#/components/schemas/BridgeRequest'
            examples:
              half-car-pothole-span:
                summary: MATH.md section 8, row 1 (examples/bridge-half-car.json)
                value:
                  vehicle:
                    model: rigid_body
                    mass: 36000
                    pitch_inertia: 144000
                    axles:
                      - {position: 1.5, unsprung_mass: 2000, suspension_stiffness: 4.0e+6, tire_stiffness: 1.2e+7, suspension_damping: 2.0e+4, tire_damping: 1000}
                      - {position: -1.5, unsprung_mass: 2000, suspension_stiffness: 4.0e+6, tire_stiffness: 1.2e+7, suspension_damping: 2.0e+4, tire_damping: 1000}
                  irregularity:
                    shape: cosine
                    depth: 0.02
                    width: 0.6
                    offset: 0
                  speed: 20
                  bridge:
                    span: 10
                    frequency_hz: 14
                    mass_per_length: 10000
                    damping_ratio: 0.02
                    modes: 5
                    start: 2
      responses:
        '200':
          description: The crossing, as JSON or, when `Accept` prefers it, as CSV (with `curves`, a table of the dynamic increments `sweep,speed [m/s],start [m],uncoupled [1],coupled [1]`; without, the midspan history `time [s],quasi_static [m],uncoupled [m],coupled [m]`, the interactions as computed). A batch (a body of `application/x-ndjson`) is answered `application/x-ndjson`, one such document (or problem document) a line (see **Batches** above).
          headers:
            Vary:
              $ref: '#/components/headers/VaryAccept'
            Content-Encoding:
              $ref: '#/components/headers/ContentEncoding'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/BridgeResponse'
              examples:
                half-car-pothole-span:
                  summary: The response to the example
                  value: {"vehicle_id":"bf3a47e3c41b6e83b4eaafaa926b637a7b36e3d58e7c7cf9c25fb2f058978e35","contacts":2,"speed":20.0,"static_contact_forces":[196133.0,196133.0],"warnings":[{"code":"bridge-resonance","message":"bridge mode 1 (14 Hz) lies within the band of the vehicle's 14.23 Hz harmonic, and the vehicle is 40 % of the span's mass: the uncoupled answer can overstate the response (by 18 to 33 % at resonance); the coupled one holds","pointer":"/bridge","value":14.0},{"code":"lift-off-after-passage","message":"contact 1: the peak bound of the dynamic load after the passage (219089 N) exceeds the static load (196133 N): the tyre can leave the road, where the linear model stops holding","contact":0,"value":219089.40129275073},{"code":"lift-off-after-passage","message":"contact 2: the peak bound of the dynamic load after the passage (219089 N) exceeds the static load (196133 N): the tyre can leave the road, where the linear model stops holding","contact":1,"value":219089.40129276743},{"code":"lift-off-during-passage","message":"contact 1: during the passage the total tyre load falls below 0 at t = 0.012 s (its smallest is -6504.68 N, the static load 196133 N): the tyre leaves the road, where the linear model stops holding","contact":0,"time":0.012,"value":-6504.675662962283},{"code":"lift-off-during-passage","message":"contact 2: during the passage the total tyre load falls below 0 at t = 0.16215 s (its smallest is -5742.28 N, the static load 196133 N): the tyre leaves the road, where the linear model stops holding","contact":1,"time":0.16215,"value":-5742.282515997766}],"bridge":{"flexural_rigidity":7943580797.559281,"frequencies_hz":[14.0,56.0,126.0,224.0,350.0],"t_start":0.0,"t_end":0.75,"samples":1501,"uncoupled":{"midspan_deflection":0.0024796439351992177,"static_midspan_deflection":0.000904201993449586,"dynamic_increment":1.7423561916062849,"peak_time":0.478,"smooth_road":{"midspan_deflection":0.0009471451563594479,"dynamic_increment":0.047492886789633204}},"coupled":{"midspan_deflection":0.0018642004895047092,"static_midspan_deflection":0.000904201993449586,"dynamic_increment":1.0617080066287734,"peak_time":0.4055,"smooth_road":{"midspan_deflection":0.0009161269886612443,"dynamic_increment":0.013188419510295132},"steps":3818},"resonances":[{"mode":1,"frequency_hz":14.0,"harmonics":[{"harmonic":2,"frequency_hz":14.234447481603068,"decay_rate":5.387749605159431,"damping_ratio":0.06013126547997296,"coefficients":[76872.7867463144,76872.78674631087]},{"harmonic":3,"frequency_hz":14.253175587731226,"decay_rate":5.497701940317402,"damping_ratio":0.06127352779300283,"coefficients":[129715.31473697978,129715.31473699998]}]},{"mode":2,"frequency_hz":56.0,"harmonics":[]},{"mode":3,"frequency_hz":126.0,"harmonics":[]},{"mode":4,"frequency_hz":224.0,"harmonics":[]},{"mode":5,"frequency_hz":350.0,"harmonics":[]}]},"cache":"miss"}
            application/x-ndjson:
              schema:
                $ref: '#/components/schemas/NdjsonAnswers'
              x-ndjson-line-schema:
                oneOf:
                  - $ref: '#/components/schemas/BridgeResponse'
                  - $ref: '#/components/schemas/Problem'
            text/csv; charset=utf-8; header=present:
              schema:
                type: string
                description: An RFC 4180 table, the numbers as in the JSON answer.
              examples:
                history:
                  summary: The start of a midspan history as CSV
                  value: "time [s],quasi_static [m],uncoupled [m],coupled [m]\r\n0.0,0.0,0.0,0.0\r\n"
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/UnknownVehicle'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '413':
          $ref: '#/components/responses/BodyTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Overloaded'
    options:
      operationId: preflightBridges
      tags: [compute]
      summary: CORS preflight of /bridges
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /studies:
    post:
      operationId: runStudy
      security:
        - bearerAuth: []
      tags: [compute]
      summary: A parameter study, the modes and loads of the vehicle at each value of one or more of its members
      description: |
        The paper's section 4 and Fig. 12 (docs/api.md, "POST /studies";
        MATH.md section 9): a request as for `POST /coefficients` plus
        `study`, JSON Pointers to numbers inside `/vehicle` varied
        together over a list or a grid of values. At every value the
        vehicle is rebuilt, validated and decomposed (the cache serves a
        vehicle it holds, and keeps the ones it makes, as for `POST
        /coefficients`), and the answer holds, per value, the mode
        frequencies in ascending order, per mode and contact abs(c_jp)
        (per group where frequencies repeat: `groups`), `peak_bound`,
        `rms`, the static loads and the warnings, each equal to what
        `POST /coefficients` answers for that vehicle. The vehicle must be
        given (not `vehicle_id`) and undamped. The work of every value
        (its decomposition included) is summed against `--max-work`
        before any is computed, and the values are at most `--max-points`
        (422 `limit-exceeded`). A value that makes the vehicle invalid is
        422 at the member's pointer, the detail naming the value (`study
        value K (X): ...`); a pointer that names nothing, or no number,
        is 422 at `/study/pointers/N`. A study is always computed in the
        compute pool.
      parameters:
        - $ref: '#/components/parameters/ContentEncoding'
        - $ref: '#/components/parameters/AcceptEncoding'
      requestBody:
        required: true
        content:
          application/x-ndjson:
            schema:
              $ref: '#/components/schemas/NdjsonBatch'
          application/json:
            schema:
              $ref: '#/components/schemas/StudyRequest'
            examples:
              air-steel:
                summary: Fig. 12, the quarter car's suspension from 2e6 to 8e6 N/m (examples/study-air-steel.json)
                value:
                  vehicle:
                    model: quarter_car
                    sprung_mass: 36000
                    unsprung_mass: 4000
                    suspension_stiffness: 8.0e+6
                    tire_stiffness: 2.4e+7
                  irregularity:
                    shape: cosine
                    depth: 0.01
                    width: 1.2
                  speed: 20
                  study:
                    pointers: [/vehicle/suspension_stiffness]
                    min: 2.0e+6
                    max: 8.0e+6
                    points: 7
      responses:
        '200':
          description: The study, as JSON or, when `Accept` prefers it, as CSV (one row a value, `value [SI],frequency hJ [Hz]` for each mode, `peak_bound cP [N]`, `rms cP [N]` for each contact). A batch (a body of `application/x-ndjson`) is answered `application/x-ndjson`, one such document (or problem document) a line (see **Batches** above).
          headers:
            Vary:
              $ref: '#/components/headers/VaryAccept'
            Content-Encoding:
              $ref: '#/components/headers/ContentEncoding'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StudyResponse'
              examples:
                air-steel:
                  summary: The response to the example
                  value: {"pointers":["/vehicle/suspension_stiffness"],"values":[2000000.0,3000000.0,4000000.0,5000000.0,6000000.0,7000000.0,8000000.0],"contacts":1,"speed":20.0,"vehicle_ids":["a83c89745c404e8ba2a2e3d4dd2a9d6b387e82aa625ee3db93fa6ff8f0245b42","28a7c4dda20d4b9ba1add38266cbb704d4b625c336f10cd4b55a1954bb1a732b","0c84c204ad36d3689eb775e0efa6bf38a2c06e03bbfc89066de9e5c0f296af11","2f1ed2ceec892d750fcc77ee95cb4faf8935403401a352ee0a3bd405a24a9322","a86e76c32938c78836812dc44a8d44c9297a781b3ed378990e30b649883d3fd5","709470be5cf1ee4258db5fdeadd06b03cf5e8928157e3461ccc0012ca1cf9c21","9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987"],"frequencies_hz":[[1.1393547649587017,12.835732655367357],[1.3688387329369338,13.084977489938808],[1.5514110546520867,13.33115420498138],[1.703464097939626,13.574275379297998],[1.8336195438784968,13.814368414183383],[1.9471160341824671,14.051472085600354],[2.0474349837805916,14.285633759783408]],"groups":[[0,1],[0,1],[0,1],[0,1],[0,1],[0,1],[0,1]],"mode_coefficients":[[[4015.9818592761567],[359410.1629848985]],[[7003.199785194348],[346599.06372875336]],[[10246.379140922487],[334322.55635937664]],[[13623.866683634176],[322564.04803504545]],[[17058.201649921837],[311304.481503918]],[[20497.651076585316],[300523.3523061477]],[[23906.916346424234],[290199.4597743157]]],"peak_bound":[[363426.1448441746],[353602.2635139477],[344568.93550029915],[336187.9147186796],[328362.68315383984],[321021.003382733],[314106.37612073997]],"rms":[[254157.2282732928],[245132.57207568295],[236512.74804560546],[228290.57670890464],[220455.73529390502],[212995.82035920612],[205897.143135231]],"static_contact_forces":[[392266.0],[392266.0],[392266.0],[392266.0],[392266.0],[392266.0],[392266.0]],"warnings":[[],[],[],[],[],[],[]],"cache":["miss","miss","miss","miss","miss","miss","miss"]}
            application/x-ndjson:
              schema:
                $ref: '#/components/schemas/NdjsonAnswers'
              x-ndjson-line-schema:
                oneOf:
                  - $ref: '#/components/schemas/StudyResponse'
                  - $ref: '#/components/schemas/Problem'
            text/csv; charset=utf-8; header=present:
              schema:
                type: string
                description: An RFC 4180 table, the numbers as in the JSON answer.
              examples:
                air-steel:
                  summary: The first rows of the example's table
                  value: "value [SI],frequency h1 [Hz],frequency h2 [Hz],peak_bound c1 [N],rms c1 [N]\r\n2000000.0,1.1393547649587017,12.835732655367357,363426.1448441746,254157.2282732928\r\n"
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '413':
          $ref: '#/components/responses/BodyTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Overloaded'
    options:
      operationId: preflightStudies
      tags: [compute]
      summary: CORS preflight of /studies
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /vehicles:
    post:
      operationId: cacheVehicle
      security:
        - bearerAuth: []
      tags: [vehicles]
      summary: Decompose a vehicle and cache it
      description: |
        Builds and decomposes the vehicle and keeps the decomposition in
        the cache under its `vehicle_id`, the SHA-256 of the built model
        (so the same vehicle written as `quarter_car` and as `matrices` has
        one id). 201 when it was newly cached, 200 when it already was.
        The cache is bounded: an entry may later be evicted, after which
        `vehicle_id` gives 404 `unknown-vehicle` until it is posted again.
      parameters:
        - $ref: '#/components/parameters/ContentEncoding'
        - $ref: '#/components/parameters/AcceptEncoding'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/VehicleRequest'
            examples:
              half-car:
                summary: The paper's Fig. 2(b) half car
                value:
                  vehicle:
                    model: rigid_body
                    mass: 36000
                    pitch_inertia: 144000
                    axles:
                      - position: 1.5
                        unsprung_mass: 2000
                        suspension_stiffness: 4.0e+6
                        tire_stiffness: 1.2e+7
                      - position: -1.5
                        unsprung_mass: 2000
                        suspension_stiffness: 4.0e+6
                        tire_stiffness: 1.2e+7
      responses:
        '200':
          description: The vehicle was already cached.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/VehicleDocument'
        '201':
          description: The vehicle was decomposed and newly cached.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/VehicleDocument'
              examples:
                quarter-car:
                  summary: The paper's quarter car
                  value: {"vehicle_id":"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987","dofs":2,"contacts":1,"contact_positions":[0.0],"modes":[{"frequency_hz":2.0474349837805916,"modal_mass":34042.199708009415,"modal_stiffness":5633750.2607058855,"scaling":[1.0537142561516399],"shape":[0.96892659209833554,0.24734845688765872]},{"frequency_hz":14.285633759783408,"modal_mass":4025.7248202924761,"modal_stiffness":32434174.267595991,"scaling":[0.73966277220166476],"shape":[-0.028353141521529936,0.99959796886841457]}],"lemma_residual":1.5522042910257976e-16,"statically_determinate":true,"static_contact_forces":[392266.0],"equivalent_oscillators":[{"modes":[0],"frequency_hz":2.0474349837805916,"mass":[37797.52185834242],"stiffness":[6255230.286231247]},{"modes":[1],"frequency_hz":14.285633759783408,"mass":[2202.478141657586],"stiffness":[17744769.713768758]}]}
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '413':
          $ref: '#/components/responses/BodyTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Overloaded'
    options:
      operationId: preflightVehicles
      tags: [vehicles]
      summary: CORS preflight of /vehicles
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /vehicles/{id}:
    parameters:
      - $ref: '#/components/parameters/VehicleIdPath'
    get:
      operationId: getVehicle
      security:
        - bearerAuth: []
      tags: [vehicles]
      summary: The document of a cached vehicle
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: The cached vehicle's document, as `POST /vehicles` returned it.
          headers:
            ETag:
              $ref: '#/components/headers/VehicleETag'
            Cache-Control:
              $ref: '#/components/headers/ImmutableCacheControl'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/VehicleDocument'
        '304':
          description: The `If-None-Match` of the request matches the vehicle's `ETag` (`*` too, or a list that holds it, compared weakly) and the vehicle is cached; no body (its `Content-Length`, if any, is the 200's). A vehicle not in the cache is 404 whatever the tag.
          headers:
            ETag:
              $ref: '#/components/headers/VehicleETag'
            Cache-Control:
              $ref: '#/components/headers/ImmutableCacheControl'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/VehicleNotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '500':
          $ref: '#/components/responses/InternalError'
    options:
      operationId: preflightVehicle
      tags: [vehicles]
      summary: CORS preflight of /vehicles/{id}
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /livez:
    get:
      operationId: livez
      tags: [operations]
      summary: Liveness
      description: 200 as long as the process answers, draining or not.
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: The process is alive.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Liveness'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '500':
          $ref: '#/components/responses/InternalError'
    options:
      operationId: preflightLivez
      tags: [operations]
      summary: CORS preflight of /livez
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /readyz:
    get:
      operationId: readyz
      tags: [operations]
      summary: Readiness
      description: 200 while the daemon takes new work; 503 `draining` once it has been told to stop (SIGTERM or SIGINT) and finishes what is in flight.
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: Ready for new requests.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Draining'
    options:
      operationId: preflightReadyz
      tags: [operations]
      summary: CORS preflight of /readyz
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /metrics:
    get:
      operationId: metrics
      tags: [operations]
      summary: Prometheus metrics
      description: |
        The Prometheus text exposition format 0.0.4: `potholed_requests_total`
        (counter, by route and status), `potholed_request_duration_seconds`
        (histogram, by route), `potholed_inflight_requests`,
        `potholed_draining` (gauges), `potholed_cache_hits_total`,
        `potholed_cache_misses_total`, `potholed_cache_evictions_total`
        (counters), `potholed_cache_entries` and `potholed_cache_bytes`
        (gauges), `potholed_pending_bytes`, `potholed_queue_depth` and
        `potholed_connections` (gauges) and `potholed_shed_total` (counter,
        by `reason`: `connections`, `queue`, `memory`). Route labels are the
        paths of this document (`/vehicles/{id}` for every vehicle);
        `unknown` also counts the answers libmicrohttpd writes itself (a
        request line or headers past its memory, a malformed chunk line)
        and the 503 of a refused connection. The same three operational
        routes are served on `--admin-port` when it is set.
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: The metrics.
          content:
            text/plain; version=0.0.4:
              schema:
                type: string
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '500':
          $ref: '#/components/responses/InternalError'
    options:
      operationId: preflightMetrics
      tags: [operations]
      summary: CORS preflight of /metrics
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /openapi.yaml:
    get:
      operationId: openapi
      security:
        - bearerAuth: []
      tags: [operations]
      summary: This document
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: The OpenAPI document of the daemon, as built into it.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
            Cache-Control:
              description: '`no-cache`: revalidate each time (cheap: a 304); the document changes with the binary.'
              required: true
              schema:
                type: string
                const: no-cache
          content:
            application/yaml:
              schema:
                type: string
        '304':
          $ref: '#/components/responses/NotModified'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '500':
          $ref: '#/components/responses/InternalError'
    options:
      operationId: preflightOpenapi
      tags: [operations]
      summary: CORS preflight of /openapi.yaml
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /:
    get:
      operationId: dashboard
      tags: [dashboard]
      summary: The dashboard
      description: |
        The page of the dashboard: presets of the paper's vehicles and a
        3-axle truck, forms for every model, the irregularities, the
        modes and harmonics tables, the curves of the paper's Figs. 6 to 11
        per contact, the time history when `POST /simulate` exists, and an
        overlay of two vehicles. Open without a token.
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: The page.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
            Cache-Control:
              description: '`no-cache`: revalidate each time (cheap: a 304).'
              required: true
              schema:
                type: string
                const: no-cache
            Content-Security-Policy:
              $ref: '#/components/headers/ContentSecurityPolicy'
            X-Content-Type-Options:
              $ref: '#/components/headers/NoSniff'
          content:
            text/html; charset=utf-8:
              schema:
                type: string
        '304':
          $ref: '#/components/responses/NotModified'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
    options:
      operationId: preflightDashboard
      tags: [dashboard]
      summary: CORS preflight of /
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

  /assets/{name}:
    parameters:
      - name: name
        in: path
        required: true
        description: A file the page names, such as `app.0123456789ab.js` (its name carries a hash of its content).
        schema:
          type: string
    get:
      operationId: dashboardAsset
      tags: [dashboard]
      summary: A file of the dashboard
      description: The script, style sheet or icon of the page, built into the binary. Open without a token.
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '200':
          description: The file.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
            Cache-Control:
              description: The name changes with the content, so the file is cached for good.
              required: true
              schema:
                type: string
                const: public, max-age=31536000, immutable
            X-Content-Type-Options:
              $ref: '#/components/headers/NoSniff'
          content:
            text/javascript; charset=utf-8:
              schema:
                type: string
            text/css; charset=utf-8:
              schema:
                type: string
            image/svg+xml:
              schema:
                type: string
        '304':
          $ref: '#/components/responses/NotModified'
        '404':
          description: No such file (the page names the current ones).
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: '#/components/schemas/Problem'
                  - properties:
                      type:
                        const: /problems/not-found
                      status:
                        const: 404
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
    options:
      operationId: preflightDashboardAsset
      tags: [dashboard]
      summary: CORS preflight of /assets/{name}
      responses:
        '400':
          $ref: '#/components/responses/FramingError'
        '204':
          $ref: '#/components/responses/Preflight'

components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        The token of the file given to `--auth-token-file`
        (`POTHOLED_AUTH_TOKEN_FILE`), read once at start-up: 16 to 1024
        characters of RFC 6750's b64token alphabet. Required only when the
        daemon was started with it; without it every operation is open.

  parameters:
    VehicleIdPath:
      name: id
      in: path
      required: true
      description: The `vehicle_id` of a cached vehicle (64 lowercase hexadecimal digits).
      schema:
        $ref: '#/components/schemas/VehicleId'

    ContentEncoding:
      name: Content-Encoding
      in: header
      required: false
      description: |
        The body's content coding: `gzip` (or its alias `x-gzip`) is decoded
        as it arrives, and `--max-body-bytes` bounds the decoded bytes (a
        gzip bomb is 413 as soon as they pass it; gzip that is corrupt or
        truncated is 400). No header, or `identity`, is the body as it is.
        Any other coding, or more than one, is 415 before the body is read.
      schema:
        type: string
        examples: [gzip]
    AcceptEncoding:
      name: Accept-Encoding
      in: header
      required: false
      description: |
        Taking `gzip` (q above 0, or `*`), the answer goes out in gzip when
        it is 8 KiB or more, or streamed, or when identity is refused
        (`identity;q=0`). See `Content-Encoding` in the answer.
      schema:
        type: string
        examples: ['gzip, deflate, br']

  headers:
    ContentEncoding:
      description: Present, and `gzip`, when the answer is compressed (the request's `Accept-Encoding` takes gzip and the answer is 8 KiB or more or streamed); the answer then has no `Content-Length`. `Vary` then names `Accept-Encoding` too.
      required: false
      schema:
        type: string
        enum: [gzip]
    AcceptEncodingGzip:
      description: The content codings a request body may be sent in.
      required: false
      schema:
        type: string
        const: gzip
    ETag:
      description: A strong entity-tag of the content (RFC 9110 section 8.8.3).
      required: true
      schema:
        type: string
        pattern: ^"[0-9a-f]{32}"$
    VehicleETag:
      description: The strong entity-tag of a vehicle's document, its quoted `vehicle_id` (the content's hash, so the document never changes under it).
      required: true
      schema:
        type: string
        pattern: ^"[0-9a-f]{64}"$
    ImmutableCacheControl:
      description: '`public, max-age=31536000, immutable`: the content never changes under this name.'
      required: true
      schema:
        type: string
        const: public, max-age=31536000, immutable
    VaryAccept:
      description: The answer depends on `Accept` (JSON or CSV); `Accept-Encoding` joins it when the answer could go out in gzip, and `Origin` when CORS allows a list of origins.
      required: true
      schema:
        type: string
        pattern: (^|, *)Accept(,|$)
    ContentSecurityPolicy:
      description: This origin only; no inline script or style, no plugin, no framing.
      required: true
      schema:
        type: string
        pattern: ^default-src 'self'; script-src 'self'; style-src 'self';
    NoSniff:
      description: Browsers take the Content-Type as given.
      required: true
      schema:
        type: string
        const: nosniff
    Location:
      description: The vehicle's resource, `/vehicles/{vehicle_id}`.
      required: true
      schema:
        type: string
        pattern: ^/vehicles/[0-9a-f]{64}$
    Allow:
      description: The methods the path answers, for instance `POST, OPTIONS` or `GET, HEAD, OPTIONS`.
      required: true
      schema:
        type: string
        pattern: ^[A-Z]+(, ?[A-Z]+)*$
    AccessControlAllowOrigin:
      description: The request's `Origin` (or `*` when any origin is allowed); only when the origin is allowed.
      schema:
        type: string
    AccessControlAllowMethods:
      description: The methods of the path; only when the origin is allowed.
      schema:
        type: string
    AccessControlAllowHeaders:
      description: The request headers a client may send (`Content-Type, Authorization`); only when the origin is allowed.
      schema:
        type: string
    WWWAuthenticate:
      description: 'The bearer challenge of RFC 6750: `Bearer realm="potholed"`, with `error="invalid_token"` when a bearer credential was sent and refused.'
      required: true
      schema:
        type: string
        pattern: ^Bearer realm="potholed"(, error="invalid_token")?$
    AccessControlMaxAge:
      description: Seconds a preflight may be cached; only when the origin is allowed.
      schema:
        type: string
        pattern: ^[0-9]+$

  responses:
    NotModified:
      description: The `If-None-Match` of the request matches the `ETag`; no body. Its `Content-Length`, if any, is the one the 200 would have.
      headers:
        ETag:
          $ref: '#/components/headers/ETag'
    NotAcceptable:
      description: 'The `Accept` of the request takes neither `application/json` nor `text/csv`; for a batch (`Content-Type: application/x-ndjson`), it does not take `application/x-ndjson`.'
      headers:
        Vary:
          $ref: '#/components/headers/VaryAccept'
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/not-acceptable
                  status:
                    const: 406
    Preflight:
      description: CORS preflight. `Allow` always; the `Access-Control-*` headers only when an allowed `Origin` asks.
      headers:
        Allow:
          $ref: '#/components/headers/Allow'
        Access-Control-Allow-Origin:
          $ref: '#/components/headers/AccessControlAllowOrigin'
        Access-Control-Allow-Methods:
          $ref: '#/components/headers/AccessControlAllowMethods'
        Access-Control-Allow-Headers:
          $ref: '#/components/headers/AccessControlAllowHeaders'
        Access-Control-Max-Age:
          $ref: '#/components/headers/AccessControlMaxAge'
    BadRequest:
      description: The body is not JSON (`malformed-json`, with line and column; duplicate keys, invalid UTF-8, nesting too deep) or could not be read (`bad-request`).
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    enum: [/problems/malformed-json, /problems/bad-request]
                  status:
                    const: 400
          examples:
            malformed-json:
              value:
                type: /problems/malformed-json
                title: Malformed JSON
                status: 400
                detail: "line 1, column 10: duplicate object key near '\"a\"'"
                errors: []
    FramingError:
      description: >-
        Refused before routing, on every route: a request framing that
        request smuggling relies on (both `Transfer-Encoding` and
        `Content-Length`, more than one `Content-Length`, a
        `Transfer-Encoding` other than a single `chunked`, a header name that
        is not a token) or chunked encoding before HTTP/1.1; a request that
        a proxy in front could read otherwise (more than one `Host`, a
        `Host` that is not host and port, a method that is not a token, a
        control character such as a bare CR in a header value). The
        connection is closed after the answer.
      headers:
        Connection:
          description: Always `close`.
          schema:
            type: string
            const: close
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/bad-request
                  status:
                    const: 400
    UnknownVehicle:
      description: '`vehicle_id` names no cached vehicle (never cached, or evicted): post the vehicle again, or send it in full.'
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/unknown-vehicle
                  status:
                    const: 404
    VehicleNotFound:
      description: No cached vehicle has that id (`unknown-vehicle`; `not-found` when the segment is not a vehicle id at all).
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    enum: [/problems/unknown-vehicle, /problems/not-found]
                  status:
                    const: 404
    MethodNotAllowed:
      description: The path does not answer this method. `Allow` lists the methods it does answer.
      headers:
        Allow:
          $ref: '#/components/headers/Allow'
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/method-not-allowed
                  status:
                    const: 405
    BodyTooLarge:
      description: The body is larger than `--max-body-bytes` (default 1048576 bytes).
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/body-too-large
                  status:
                    const: 413
    UnsupportedMediaType:
      description: The body is not `application/json` (nor, on `POST /coefficients`, `/simulate`, `/bridges` and `/studies`, an `application/x-ndjson` batch) (a `charset` other than `utf-8`, or anything but parameters after the type, is refused too), or it has a `Content-Encoding` other than `gzip` or `identity`, or more than one coding; then `Accept-Encoding` says which coding the server decodes.
      headers:
        Accept-Encoding:
          $ref: '#/components/headers/AcceptEncodingGzip'
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/unsupported-media-type
                  status:
                    const: 415
    Unprocessable:
      description: |
        The document is JSON but is refused: `invalid-request` (wrong type,
        unknown or missing member, non-finite or out-of-range number, a
        number too large for a double, a document that is not an object),
        `not-symmetric`, `mass-not-positive-definite`,
        `stiffness-not-positive-definite`, `dimension-mismatch`,
        `limit-exceeded` or `ill-conditioned` (a damped vehicle).
        `errors[].pointer` names each member at fault.
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    enum:
                      - /problems/invalid-request
                      - /problems/not-symmetric
                      - /problems/mass-not-positive-definite
                      - /problems/stiffness-not-positive-definite
                      - /problems/dimension-mismatch
                      - /problems/limit-exceeded
                      - /problems/ill-conditioned
                  status:
                    const: 422
          examples:
            not-symmetric:
              value:
                type: /problems/not-symmetric
                title: Matrix is not symmetric
                status: 422
                detail: '/vehicle/mass: entries (0,1) = 1 and (1,0) = 2 differ by more than 1e-9 of the largest entry'
                errors:
                  - pointer: /vehicle/mass
                    message: entries (0,1) = 1 and (1,0) = 2 differ by more than 1e-9 of the largest entry
    InternalError:
      description: '`no-convergence` (the eigensolver failed), `out-of-memory` or `internal-error`.'
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    enum:
                      - /problems/no-convergence
                      - /problems/out-of-memory
                      - /problems/internal-error
                  status:
                    const: 500
    Unauthorized:
      description: |
        The daemon was started with `--auth-token-file` and the request
        carries no bearer token (no `Authorization`, or another scheme),
        a malformed one, a wrong one, or more than one `Authorization`
        header. A request with a body is refused from its headers, before
        the body is read, and the connection is then closed.
      headers:
        WWW-Authenticate:
          $ref: '#/components/headers/WWWAuthenticate'
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/unauthorized
                  status:
                    const: 401
          examples:
            missing:
              value:
                type: /problems/unauthorized
                title: Unauthorized
                status: 401
                detail: 'this route needs a bearer token: send Authorization: Bearer <token>'
                errors: []
    Overloaded:
      description: |
        Shed: every compute worker is busy and `--queue-limit` requests
        wait, or the answers not yet taken by their clients hold
        `--max-pending-bytes`. Nothing was computed; send the request
        again after `Retry-After` seconds (or to another replica). A new
        connection past `--connection-limit` or
        `--per-ip-connection-limit` gets the same answer on any path, and
        is then closed. A batch (`Content-Type: application/x-ndjson`)
        past `--max-batches` batches running is refused the same way,
        before any line is read.
      headers:
        Retry-After:
          description: Seconds to wait before retrying (RFC 9110 section 10.2.3, delay-seconds).
          required: true
          schema:
            type: string
            pattern: ^[1-9][0-9]*$
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/overloaded
                  status:
                    const: 503
          example:
            type: /problems/overloaded
            title: Service is overloaded
            status: 503
            detail: 'every worker is busy and 64 computations wait (--queue-limit): retry later'
            errors: []
    Draining:
      description: The daemon is shutting down and takes no new work.
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: '#/components/schemas/Problem'
              - properties:
                  type:
                    const: /problems/draining
                  status:
                    const: 503

  schemas:
    # ---- shared ------------------------------------------------------------
    VehicleId:
      description: SHA-256 of the built model in its canonical binary form (`src/pipeline/hash.h`), 64 lowercase hexadecimal digits. The same vehicle written as any model has the same id.
      type: string
      pattern: ^[0-9a-f]{64}$
    Parameter:
      description: A mass (kg), inertia (kg m^2) or stiffness (N/m) of a built-in model, > 0 and at most 1e30.
      type: number
      exclusiveMinimum: 0
      maximum: 1.0e+30
    Matrix:
      description: A matrix as an array of rows of equal length; every entry of magnitude at most 1e30.
      type: array
      minItems: 1
      items:
        type: array
        minItems: 1
        items:
          type: number
          minimum: -1.0e+30
          maximum: 1.0e+30
    Offset:
      description: Start of the irregularity along the road, m, from 0 to 1e6; default 0.
      type: number
      minimum: 0
      maximum: 1000000
      default: 0
    Damping:
      description: A damping coefficient of a built-in model, N s/m, >= 0 and at most 1e30; default 0 (no damper).
      type: number
      minimum: 0
      maximum: 1.0e+30
      default: 0
    DampingMethod:
      description: |
        How a damped vehicle is decomposed (docs/model.md section 6): `exact`, the
        state-space eigenproblem of Q = [[0, I], [-M^-1 K, -M^-1 C]]; or
        `modal`, the undamped modes with the modal damping phi_j^T C phi_j
        and the off-diagonal modal damping dropped (exact for proportional
        damping; see `nonproportionality`). Ignored for an undamped
        vehicle. Part of the `vehicle_id` of a damped vehicle.
      type: string
      enum: [exact, modal]
      default: exact

    # ---- vehicles ------------------------------------------------------------
    Vehicle:
      description: |
        A linear vehicle, one of four models. A vehicle that is not
        physical is refused, never repaired: a matrix that is not symmetric
        (relative tolerance 1e-9 of its largest entry: `not-symmetric`), M
        not positive definite (`mass-not-positive-definite`), K_int not
        positive definite (`invalid-request` at `/vehicle/contact_stiffness`),
        K = Kbar + S_v^T K_int S_v not positive definite
        (`stiffness-not-positive-definite`: a mechanism, or a vehicle not
        resting on the ground), dimensions that disagree
        (`dimension-mismatch`), a value that is non-finite or negative where
        the physics forbids it (`invalid-request`).
      oneOf:
        - $ref: '#/components/schemas/QuarterCar'
        - $ref: '#/components/schemas/RigidBody'
        - $ref: '#/components/schemas/Articulated'
        - $ref: '#/components/schemas/Matrices'
      discriminator:
        propertyName: model
        mapping:
          quarter_car: '#/components/schemas/QuarterCar'
          rigid_body: '#/components/schemas/RigidBody'
          articulated: '#/components/schemas/Articulated'
          matrices: '#/components/schemas/Matrices'
    QuarterCar:
      description: 'A quarter car. The DOFs are [sprung, unsprung]; one contact, at l = 0; gravity acts on both DOFs.'
      type: object
      additionalProperties: false
      required: [model, sprung_mass, unsprung_mass, suspension_stiffness, tire_stiffness]
      properties:
        model:
          type: string
          const: quarter_car
        sprung_mass:
          $ref: '#/components/schemas/Parameter'
          description: Sprung mass m_s, kg, > 0 and <= 1e30.
        unsprung_mass:
          $ref: '#/components/schemas/Parameter'
          description: Unsprung mass m_u, kg, > 0 and <= 1e30.
        suspension_stiffness:
          $ref: '#/components/schemas/Parameter'
          description: Suspension stiffness k_s, N/m, > 0 and <= 1e30.
        tire_stiffness:
          $ref: '#/components/schemas/Parameter'
          description: Tyre stiffness k_t, N/m, > 0 and <= 1e30.
        suspension_damping:
          $ref: '#/components/schemas/Damping'
          description: Suspension damper c_s, N s/m, in parallel with k_s; >= 0, default 0.
        tire_damping:
          $ref: '#/components/schemas/Damping'
          description: Tyre damper c_t, N s/m, in parallel with k_t; >= 0, default 0.
        damping_method:
          $ref: '#/components/schemas/DampingMethod'
    RigidBody:
      description: |
        A pitch-plane rigid body on any number of axles. The DOFs are
        [heave of the centre of mass, pitch, axle_1 heave, ..., axle_k
        heave]; the contacts follow the order of the axles, and contact i
        lies l_i = max_j(position_j) - position_i behind the foremost axle.
        Gravity acts on every heave DOF, not on the pitch. One axle is
        refused as a mechanism (422 `stiffness-not-positive-definite`, the
        pitch being free). At most `--max-contacts` axles (default 64) and
        `--max-dofs` - 2 (default 198).
      type: object
      additionalProperties: false
      required: [model, mass, pitch_inertia, axles]
      properties:
        model:
          type: string
          const: rigid_body
        mass:
          $ref: '#/components/schemas/Parameter'
          description: Body mass, kg, > 0 and <= 1e30.
        pitch_inertia:
          $ref: '#/components/schemas/Parameter'
          description: Pitch inertia about the centre of mass, kg m^2, > 0 and <= 1e30.
        axles:
          type: array
          minItems: 2
          items:
            $ref: '#/components/schemas/Axle'
        damping_method:
          $ref: '#/components/schemas/DampingMethod'
    Axle:
      type: object
      additionalProperties: false
      required: [position, unsprung_mass, suspension_stiffness, tire_stiffness]
      properties:
        position:
          description: Distance of the axle from the centre of mass, m, positive forward; magnitude <= 1e6.
          type: number
          minimum: -1000000
          maximum: 1000000
        unsprung_mass:
          $ref: '#/components/schemas/Parameter'
          description: Unsprung mass of the axle, kg, > 0 and <= 1e30.
        suspension_stiffness:
          $ref: '#/components/schemas/Parameter'
          description: Suspension stiffness between the body and the axle, N/m, > 0 and <= 1e30.
        tire_stiffness:
          $ref: '#/components/schemas/Parameter'
          description: Tyre stiffness between the axle and the road, N/m, > 0 and <= 1e30.
        suspension_damping:
          $ref: '#/components/schemas/Damping'
          description: Suspension damper, N s/m, acting along the suspension spring; >= 0, default 0.
        tire_damping:
          $ref: '#/components/schemas/Damping'
          description: Tyre damper between the axle and the road, N s/m; >= 0, default 0.
    Matrices:
      description: |
        The paper's notation, matrices as arrays of rows: n DOFs (at most
        `--max-dofs`, default 200) and m contacts (at most `--max-contacts`,
        default 64). Every matrix entry has magnitude <= 1e30; M, Kbar and
        K_int must be symmetric (relative tolerance 1e-9 of the largest
        entry).
      type: object
      additionalProperties: false
      required: [model, mass, free_stiffness, sensor, contact_stiffness, contact_positions]
      properties:
        model:
          type: string
          const: matrices
        mass:
          $ref: '#/components/schemas/Matrix'
          description: M, n x n, kg (kg m^2 for rotations); symmetric positive definite.
        free_stiffness:
          $ref: '#/components/schemas/Matrix'
          description: Kbar, n x n, N/m; the stiffness of the vehicle with no springs to the ground; symmetric.
        sensor:
          $ref: '#/components/schemas/Matrix'
          description: 'S_v, m x n: z_contact = S_v z.'
        contact_stiffness:
          $ref: '#/components/schemas/Matrix'
          description: K_int, m x m, N/m; symmetric positive definite (every contact needs a tyre).
        contact_positions:
          description: l, m entries, m; each contact's distance behind the leading contact, from 0 to 1e6; the smallest must be 0.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
            maximum: 1000000
        gravity_dofs:
          description: n flags (422 `dimension-mismatch` otherwise), 0 or 1 (JSON integers; 1.0 is refused), naming the translational DOFs gravity acts on. Without it there are no static loads (`static_contact_forces` is absent) and no lift-off warnings.
          type: array
          minItems: 1
          items:
            type: integer
            enum: [0, 1]
        free_damping:
          $ref: '#/components/schemas/Matrix'
          description: Cbar, n x n, N s/m; the damping of the vehicle with no dampers to the ground; symmetric. Default 0. C = Cbar + S_v^T C_int S_v must be positive semidefinite (dampers dissipate; `invalid-request` otherwise).
        contact_damping:
          $ref: '#/components/schemas/Matrix'
          description: C_int, m x m, N s/m; the interaction (tyre) damping; symmetric positive semidefinite. Default 0.
        damping_method:
          $ref: '#/components/schemas/DampingMethod'
    # ---- the articulated model ----------------------------------------------
    Articulated:
      description: |
        A tractor and a semitrailer joined by a pinned kingpin (the usual
        5-axle truck), in the pitch plane. The DOFs are [tractor heave at
        its centre of mass, tractor pitch, trailer pitch, axle_1 heave, ...,
        axle_k heave]: the pin gives the trailer no heave of its own, its
        centre of mass rising by z_1 + p_1 t_1 - p_2 t_2. The contacts follow
        the order of the axles; a trailer axle lies at p_1 - p_2 + position
        from the tractor's centre of mass, and contact i lies at its
        distance behind the foremost axle. Gravity acts on the tractor's
        heave and every axle (the trailer's weight through the pin). At
        least one axle on each body (`invalid-request` at `/vehicle/axles`);
        a tractor or a trailer that can pitch freely is a mechanism (422
        `stiffness-not-positive-definite`). At most `--max-contacts` axles
        (default 64) and `--max-dofs` - 3 (default 197).
      type: object
      additionalProperties: false
      required: [model, tractor, trailer, kingpin, axles]
      properties:
        model:
          type: string
          const: articulated
        tractor:
          $ref: '#/components/schemas/ArticulatedBody'
        trailer:
          $ref: '#/components/schemas/ArticulatedBody'
        kingpin:
          $ref: '#/components/schemas/Kingpin'
        axles:
          type: array
          minItems: 2
          items:
            $ref: '#/components/schemas/ArticulatedAxle'
        damping_method:
          $ref: '#/components/schemas/DampingMethod'
    ArticulatedBody:
      description: One body of an articulated vehicle.
      type: object
      additionalProperties: false
      required: [mass, pitch_inertia]
      properties:
        mass:
          $ref: '#/components/schemas/Parameter'
          description: Body mass, kg, > 0 and <= 1e30.
        pitch_inertia:
          $ref: '#/components/schemas/Parameter'
          description: Pitch inertia about the body's centre of mass, kg m^2, > 0 and <= 1e30.
    Kingpin:
      description: Where the kingpin joins the two bodies, m, positive forward.
      type: object
      additionalProperties: false
      required: [tractor_position, trailer_position]
      properties:
        tractor_position:
          description: p_1, the kingpin's distance from the tractor's centre of mass, m, positive forward (usually negative, behind it); magnitude <= 1e6.
          type: number
          minimum: -1000000
          maximum: 1000000
        trailer_position:
          description: p_2, the kingpin's distance ahead of the trailer's centre of mass, m; > 0 (a kingpin at or behind it is refused) and <= 1e6.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
    ArticulatedAxle:
      type: object
      additionalProperties: false
      required: [body, position, unsprung_mass, suspension_stiffness, tire_stiffness]
      properties:
        body:
          description: The body the axle's suspension hangs from.
          type: string
          enum: [tractor, trailer]
        position:
          description: Distance of the axle from the centre of mass of its body, m, positive forward; magnitude <= 1e6.
          type: number
          minimum: -1000000
          maximum: 1000000
        unsprung_mass:
          $ref: '#/components/schemas/Parameter'
          description: Unsprung mass of the axle, kg, > 0 and <= 1e30.
        suspension_stiffness:
          $ref: '#/components/schemas/Parameter'
          description: Suspension stiffness between the body and the axle, N/m, > 0 and <= 1e30.
        tire_stiffness:
          $ref: '#/components/schemas/Parameter'
          description: Tyre stiffness between the axle and the road, N/m, > 0 and <= 1e30.
        suspension_damping:
          $ref: '#/components/schemas/Damping'
          description: Suspension damper, N s/m, acting along the suspension spring; >= 0, default 0.
        tire_damping:
          $ref: '#/components/schemas/Damping'
          description: Tyre damper between the axle and the road, N s/m; >= 0, default 0.

    VehicleRequest:
      description: The body of `POST /vehicles`.
      type: object
      additionalProperties: false
      required: [vehicle]
      properties:
        vehicle:
          $ref: '#/components/schemas/Vehicle'

    # ---- irregularities ------------------------------------------------------
    Irregularity:
      description: |
        An irregularity on [0, b], zero elsewhere; the leading contact
        reaches x = 0 at t = 0. Depth a > 0 is a pothole and a < 0 a bump;
        elevation is positive upward.
      oneOf:
        - $ref: '#/components/schemas/ShapedIrregularity'
        - $ref: '#/components/schemas/ProfileIrregularity'
      discriminator:
        propertyName: shape
        mapping:
          cosine: '#/components/schemas/ShapedIrregularity'
          half_sine: '#/components/schemas/ShapedIrregularity'
          profile: '#/components/schemas/ProfileIrregularity'
    ShapedIrregularity:
      description: |
        `cosine`: r(x) = -(a/2)(1 - cos(2 pi x / b)); `half_sine`:
        r(x) = -a sin(pi x / b); on [0, b].
      type: object
      additionalProperties: false
      required: [shape, depth, width]
      properties:
        shape:
          type: string
          enum: [cosine, half_sine]
        depth:
          description: Depth a, m; non-zero (> 0 a pothole, < 0 a bump), magnitude <= 100.
          type: number
          minimum: -100
          maximum: 100
          not:
            const: 0
        width:
          description: Width b, m, > 0 and <= 1e6.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
        offset:
          $ref: '#/components/schemas/Offset'
    ProfileIrregularity:
      description: |
        A sampled profile, piecewise linear through (x_k, elevation_k), x
        measured from the first sample; b = x_last - x_first. It must leave
        and rejoin the road level (first and last elevations 0: a step
        would need an impulsive force) and must not be flat. At most
        `--max-profile-points` samples (default 100000).
      type: object
      additionalProperties: false
      required: [shape, x, elevation]
      properties:
        shape:
          type: string
          const: profile
        x:
          description: Sample positions, m, strictly increasing, magnitude <= 1e6; at least 2.
          type: array
          minItems: 2
          items:
            type: number
            minimum: -1000000
            maximum: 1000000
        elevation:
          description: Elevations, m, positive upward, magnitude <= 100; as many as `x` (422 `dimension-mismatch` otherwise), the first and last 0, not all 0.
          type: array
          minItems: 2
          items:
            type: number
            minimum: -100
            maximum: 100
        offset:
          $ref: '#/components/schemas/Offset'

    # ---- the compute request -------------------------------------------------
    Grid:
      description: |
        Evenly spaced points from `min` to `max`, both included.
      type: object
      additionalProperties: false
      required: [min, max, points]
      properties:
        min:
          description: First point, > 0.
          type: number
          exclusiveMinimum: 0
        max:
          description: Last point, > min.
          type: number
          exclusiveMinimum: 0
        points:
          description: Number of points, an integer from 2 to `--max-points` (default 100000; beyond it 422 `limit-exceeded`). Must be a JSON integer (2.0 is refused).
          type: integer
          minimum: 2
    CurveRequest:
      description: The curves to compute; either grid or both. An empty object asks for none.
      type: object
      additionalProperties: false
      properties:
        b_over_v:
          description: A grid of b/v, s, at the request's speed; min > 0, max <= 1e6. The width varies while the depth and shape stay; a profile is stretched. Only for a single irregularity (refused for a sequence of two or more).
          allOf:
            - $ref: '#/components/schemas/Grid'
          properties:
            max:
              maximum: 1000000
        speed:
          description: A grid of speeds, m/s, at the request's irregularity; from 1e-3 to 1e4.
          allOf:
            - $ref: '#/components/schemas/Grid'
          properties:
            min:
              minimum: 0.001
            max:
              maximum: 10000
    ComputeRequest:
      description: |
        The body of `POST /coefficients` (docs/api.md, "Request document"). It
        carries exactly one of `vehicle` (the vehicle in full) and
        `vehicle_id` (a vehicle cached by `POST /vehicles` or by an earlier
        compute; 404 `unknown-vehicle` when it is not in the cache).
      type: object
      additionalProperties: false
      required: [irregularity, speed]
      oneOf:
        - required: [vehicle]
        - required: [vehicle_id]
      properties:
        vehicle:
          $ref: '#/components/schemas/Vehicle'
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        irregularity:
          description: One irregularity, or an array of them, a sequence along the road (item k starts at its `offset`, and b is the overall extent max(o_k + b_k)). At most `--max-irregularities` (default 1000).
          oneOf:
            - $ref: '#/components/schemas/Irregularity'
            - type: array
              minItems: 1
              items:
                $ref: '#/components/schemas/Irregularity'
        speed:
          description: Speed v, m/s, from 1e-3 to 1e4.
          type: number
          minimum: 0.001
          maximum: 10000
        frequency_tolerance:
          description: A mode joins the current harmonic when its frequency is within this fraction of the frequency of the harmonic's first mode; 0 groups only identical frequencies. >= 0, default 0.01.
          type: number
          minimum: 0
          default: 0.01
        curves:
          $ref: '#/components/schemas/CurveRequest'
        duration:
          description: Taken so that one scenario document feeds both `POST /coefficients` and `POST /simulate`; checked as `POST /simulate` checks it (422 at `/duration` otherwise), then ignored.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
        sample_rate:
          description: As `duration`, checked as `POST /simulate` checks it, then ignored.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000000
        loads:
          $ref: '#/components/schemas/Loads'
        reduction:
          $ref: '#/components/schemas/ReductionRequest'

    ReductionRequest:
      description: |
        Asks which of the vehicle's equivalent oscillators a bridge of
        frequency `bridge_frequency_hz` needs (docs/model.md, "Equivalent
        oscillators"; the paper's section 5.3): the answer's `reduction`
        keeps the groups of numerically equal frequencies within `band` of
        the bridge's frequency and those whose share sum_p abs(c_gp)
        reaches `threshold` of the largest. A value outside its range is
        422 at its member (`/reduction/band`, say).
      type: object
      additionalProperties: false
      required: [bridge_frequency_hz]
      properties:
        bridge_frequency_hz:
          description: f_b, Hz, the bridge's natural frequency; > 0 and <= 1e6.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
        band:
          description: Keep the groups with abs(f_g - f_b) <= band f_b; >= 0 and < 1, default 0.1.
          type: number
          minimum: 0
          exclusiveMaximum: 1
          default: 0.1
        threshold:
          description: Keep the groups whose share sum_p abs(c_gp) is at least this fraction of the largest share; 0 keeps all, 1 the largest. From 0 to 1, default 0.05.
          type: number
          minimum: 0
          maximum: 1
          default: 0.05

    Loads:
      description: What `contact_forces` of `POST /simulate` holds, the dynamic tyre load (`dynamic`, the default) or the total one, static + dynamic (`total`); anything else is 422 at `/loads`. `POST /coefficients` takes it and ignores it.
      type: string
      enum: [dynamic, total]
      default: dynamic

    Warning:
      description: |
        Something an answer tells besides its numbers (docs/api.md,
        "Warnings"); it never refuses the request. `message` is a sentence
        for a person, in which contacts, modes and harmonics count from 1;
        the other members are for programs and index from 0.
      type: object
      additionalProperties: false
      required: [code, message, value]
      properties:
        code:
          description: |
            `lift-off-after-passage`: the bound of the dynamic load after the passage exceeds the static load;
            `lift-off-during-passage`: the total load falls below 0 during the passage;
            `lift-off`: a sample of the time history has a total load below 0 (`time` the first);
            `barely-touches`: a static load within 1e-9 of the weight of 0;
            `frequency-low` / `frequency-high`: a natural frequency below 0.3 Hz or above 50 Hz;
            `depth`: a depth or height above 0.3 m;
            `speed`: a speed above 60 m/s;
            `axle-distance`: an axle over 20 m from its body's centre;
            `bridge-resonance`: a bridge frequency within `band` of a vehicle frequency while the vehicle's mass is above 5 % of the span's (`POST /bridges`).
          type: string
          enum: [lift-off-after-passage, lift-off-during-passage, lift-off, barely-touches, frequency-low, frequency-high, depth, speed, axle-distance, bridge-resonance]
        message:
          description: One sentence for a person (contacts, modes and harmonics counted from 1).
          type: string
        contact:
          description: The contact it concerns, 0-based (an index of the per-contact arrays); absent when it concerns none.
          type: integer
          minimum: 0
        pointer:
          description: The JSON Pointer (RFC 6901) of the request member it concerns, such as `/vehicle/axles/1/position`; absent when none.
          type: string
        time:
          description: The first instant it holds, s; absent when it has none.
          type: number
        value:
          description: The quantity the message names, in its unit (N, Hz, m or m/s).
          type: number

    SimulateRequest:
      description: |
        The body of `POST /simulate` (docs/api.md, "Time histories"): exactly one
        of `vehicle` and `vehicle_id` (a cached vehicle; 404
        `unknown-vehicle` when it is not cached; `potholed simulate` takes
        `vehicle` only).
      type: object
      additionalProperties: false
      required: [irregularity, speed, duration, sample_rate]
      oneOf:
        - required: [vehicle]
        - required: [vehicle_id]
      properties:
        vehicle:
          $ref: '#/components/schemas/Vehicle'
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        irregularity:
          description: One irregularity, or an array of them (as for `POST /coefficients`).
          oneOf:
            - $ref: '#/components/schemas/Irregularity'
            - type: array
              minItems: 1
              items:
                $ref: '#/components/schemas/Irregularity'
        speed:
          description: Speed v, m/s, from 1e-3 to 1e4.
          type: number
          minimum: 0.001
          maximum: 10000
        duration:
          description: The time span, s, from the leading contact reaching the irregularity (t = 0); > 0 and <= 1e6.
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
        sample_rate:
          description: Samples per second, Hz, > 0 and <= 1e9. The samples are t_i = i / sample_rate for i = 0 .. floor(duration x sample_rate); their number times the contacts may be at most 1000000 (422 `limit-exceeded` beyond).
          type: number
          exclusiveMinimum: 0
          maximum: 1000000000
        loads:
          $ref: '#/components/schemas/Loads'
        frequency_tolerance:
          description: Taken so that one scenario document feeds both routes; checked as `POST /coefficients` checks it, then ignored.
          type: number
          minimum: 0
        curves:
          allOf:
            - $ref: '#/components/schemas/CurveRequest'
          description: Taken so that one scenario document feeds both routes; checked as `POST /coefficients` checks it, then ignored.
        reduction:
          allOf:
            - $ref: '#/components/schemas/ReductionRequest'
          description: Taken so that one scenario document feeds both routes; checked as `POST /coefficients` checks it, then ignored.

    # ---- responses -----------------------------------------------------------
    Mode:
      description: One mode of the undamped vehicle (paper section 2).
      type: object
      additionalProperties: false
      required: [frequency_hz, modal_mass, modal_stiffness, scaling, shape]
      properties:
        frequency_hz:
          description: Natural frequency f_j, Hz, > 0. Modes are sorted by ascending frequency.
          type: number
          exclusiveMinimum: 0
        modal_mass:
          description: Modal mass m~_j = phi_j^T M phi_j, kg.
          type: number
          exclusiveMinimum: 0
        modal_stiffness:
          description: Modal stiffness k~_j = phi_j^T K phi_j, N/m.
          type: number
          exclusiveMinimum: 0
        scaling:
          description: Row j of the model scaling matrix A = K~^-1 phi^T S_v^T K_int (eq. 7), one entry per contact (m).
          type: array
          minItems: 1
          items:
            type: number
        shape:
          description: Mode shape phi_j, one entry per DOF (n), of unit Euclidean norm; its first component of largest magnitude (ties within 1e-6) is positive.
          type: array
          minItems: 1
          items:
            type: number
    Harmonic:
      description: One harmonic of the contact forces after `reference_time`; a group of modes whose frequencies lie within `frequency_tolerance` of its first mode's.
      type: object
      additionalProperties: false
      required: [frequency_hz, modes, gamma, phi, alpha, coefficients, phase, envelope]
      properties:
        frequency_hz:
          description: f_h, Hz, the mean frequency of its modes.
          type: number
          exclusiveMinimum: 0
        modes:
          description: Indices into `modes`, ascending.
          type: array
          minItems: 1
          items:
            type: integer
            minimum: 0
        gamma:
          description: gamma_h = f_h b / v (eq. 19), dimensionless; b is the overall extent for a sequence.
          type: number
          minimum: 0
        phi:
          description: The dynamic amplification factor Phi(gamma_h), dimensionless, >= 0; null for a sequence of two or more irregularities.
          type: [number, 'null']
          minimum: 0
        alpha:
          description: alpha_hp(v) = |a| |sum_{j in h} a_jp k~_j S_j(v)| (eq. 33), N, one per contact; null for a sequence of two or more irregularities. For a harmonic of one mode, coefficients = alpha * phi.
          type: [array, 'null']
          minItems: 1
          items:
            type: number
            minimum: 0
        coefficients:
          description: C_hp, N, the amplitude of the harmonic at contact p at `reference_time`, one per contact.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        phase:
          description: phase_hp, rad, in [-pi, pi], so that F_p(t) = sum_h C_hp cos(2 pi f_h (t - t_free) + phase_hp); one per contact. The sign follows F_c = K_int (S_v z - r).
          type: array
          minItems: 1
          items:
            type: number
            minimum: -3.1415926535897931
            maximum: 3.1415926535897931
        envelope:
          description: sum_{j in h} |c_jp|, N, the largest amplitude the beat of a grouped harmonic can reach (equal to `coefficients` for one mode); one per contact.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
    DampedHarmonic:
      description: |
        One decaying harmonic of a damped vehicle after `reference_time`
        (docs/model.md section 6): one conjugate pair of state-space eigenvalues
        lambda (Im > 0), or one real eigenvalue (frequency 0). At contact p
        it contributes coefficients[p] e^{-decay_rate (t - t_free)}
        cos(2 pi frequency_hz (t - t_free) + phase[p]). Harmonics are not
        grouped (`frequency_tolerance` does not apply); `phi` and `alpha`
        are null.
      type: object
      additionalProperties: false
      required: [frequency_hz, decay_rate, damping_ratio, modes, gamma, phi, alpha, coefficients, phase, envelope]
      properties:
        frequency_hz:
          description: The damped frequency Im(lambda) / (2 pi), Hz; 0 for a real eigenvalue.
          type: number
          minimum: 0
        decay_rate:
          description: -Re(lambda), 1/s, >= 0.
          type: number
          minimum: 0
        damping_ratio:
          description: -Re(lambda) / |lambda|, dimensionless, from 0 to 1 (1 for a real eigenvalue).
          type: number
          minimum: 0
          maximum: 1
        modes:
          description: The index of its entry in `damped_modes` (one).
          type: array
          minItems: 1
          maxItems: 1
          items:
            type: integer
            minimum: 0
        gamma:
          description: frequency_hz b / v, dimensionless; b is the overall extent for a sequence.
          type: number
          minimum: 0
        phi:
          description: Always null for a damped vehicle.
          type: 'null'
        alpha:
          description: Always null for a damped vehicle.
          type: 'null'
        coefficients:
          description: The amplitude |d_hp| at `reference_time`, N, one per contact.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        phase:
          description: arg(d_hp), rad, in [-pi, pi]; 0 or pi for a real eigenvalue. One per contact.
          type: array
          minItems: 1
          items:
            type: number
            minimum: -3.1415926535897931
            maximum: 3.1415926535897931
        envelope:
          description: Equal to `coefficients` (one term).
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
    DampedMode:
      description: One state-space eigenvalue lambda of a damped vehicle (Im >= 0; a conjugate pair is listed once).
      type: object
      additionalProperties: false
      required: [eigenvalue, frequency_hz, decay_rate, damping_ratio]
      properties:
        eigenvalue:
          description: '[Re(lambda), Im(lambda)], 1/s; Re <= 0, Im >= 0.'
          type: array
          minItems: 2
          maxItems: 2
          items:
            type: number
        frequency_hz:
          description: Im(lambda) / (2 pi), Hz.
          type: number
          minimum: 0
        decay_rate:
          description: -Re(lambda), 1/s.
          type: number
          minimum: 0
        damping_ratio:
          description: -Re(lambda) / |lambda|.
          type: number
          minimum: 0
          maximum: 1
    DampedMembers:
      description: The members a damped vehicle adds to the vehicle and compute documents (all three or none).
      dependentRequired:
        damping_method: [nonproportionality, damped_modes]
        nonproportionality: [damping_method, damped_modes]
        damped_modes: [damping_method, nonproportionality]
    DampingMethodUsed:
      description: The method the damped vehicle was decomposed by.
      type: string
      enum: [exact, modal]
    Nonproportionality:
      description: |
        max over j != k of |c~_jk| / sqrt(c~_jj c~_kk), c~ = Phi^T C Phi the
        modal damping (any normalisation of the modes gives the same):
        0 for proportional damping (C = a M + b K), at most 1. It is how far
        the modal method's dropped coupling reaches, reported with either
        method.
      type: number
      minimum: 0
    DampedModes:
      description: The state-space eigenvalues, by ascending damped frequency, then decay rate; harmonic h is entry h.
      type: array
      minItems: 1
      items:
        $ref: '#/components/schemas/DampedMode'
    CurveValues:
      description: '[harmonic][contact][grid point] values.'
      type: array
      minItems: 1
      items:
        type: array
        minItems: 1
        items:
          type: array
          minItems: 2
          items:
            type: number
            minimum: 0
    Curves:
      description: |
        The curves asked for in the request's `curves`: the three `b_over_v`
        members when a b/v grid was asked, the three `speed` members when a
        speed grid was asked (docs/model.md section 4, Figs. 6-11). Absent from the
        response when no grid was asked.
      type: object
      additionalProperties: false
      minProperties: 3
      dependentRequired:
        b_over_v: [phi, coefficients_vs_b_over_v]
        phi: [b_over_v, coefficients_vs_b_over_v]
        coefficients_vs_b_over_v: [b_over_v, phi]
        speed: [alpha, coefficients_vs_speed]
        alpha: [speed, coefficients_vs_speed]
        coefficients_vs_speed: [speed, alpha]
      properties:
        b_over_v:
          description: The b/v grid, s (k points).
          type: array
          minItems: 2
          items:
            type: number
            exclusiveMinimum: 0
        phi:
          description: Phi_h(b/v) = Phi(f_h b/v), [harmonic][point], dimensionless (Fig. 10); null for a damped vehicle.
          oneOf:
            - type: array
              minItems: 1
              items:
                type: array
                minItems: 2
                items:
                  type: number
                  minimum: 0
            - type: 'null'
        coefficients_vs_b_over_v:
          $ref: '#/components/schemas/CurveValues'
          description: C_hp against b/v at the request's speed, N, [harmonic][contact][point] (Figs. 6, 7).
        speed:
          description: The speed grid, m/s (k points).
          type: array
          minItems: 2
          items:
            type: number
            exclusiveMinimum: 0
        alpha:
          description: alpha_hp(v), N, [harmonic][contact][point] (Fig. 11); null for a sequence of two or more irregularities, and for a damped vehicle.
          oneOf:
            - $ref: '#/components/schemas/CurveValues'
            - type: 'null'
        coefficients_vs_speed:
          $ref: '#/components/schemas/CurveValues'
          description: C_hp against speed at the request's irregularity, N, [harmonic][contact][point] (Figs. 8, 9).
    ComputeResponse:
      allOf:
        - $ref: '#/components/schemas/DampedMembers'
      description: |
        The response of `POST /coefficients` (docs/api.md, "Response document");
        `potholed compute` prints the same document without `cache`. After
        `reference_time` the dynamic contact force at contact p is
        F_p(t) = sum_h coefficients[p] cos(2 pi f_h (t - t_free) + phase[p]),
        exact for every vehicle when a harmonic holds one mode.
      type: object
      additionalProperties: false
      required:
        - vehicle_id
        - dofs
        - contacts
        - contact_positions
        - modes
        - lemma_residual
        - statically_determinate
        - speed
        - reference_time
        - harmonics
        - peak_bound
        - rms
        - warnings
        - cache
      properties:
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        dofs:
          description: n, the degrees of freedom.
          type: integer
          minimum: 1
        contacts:
          description: m, the contacts (axles).
          type: integer
          minimum: 1
        contact_positions:
          $ref: '#/components/schemas/ContactPositions'
        modes:
          description: The n modes, by ascending frequency.
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/Mode'
        lemma_residual:
          $ref: '#/components/schemas/LemmaResidual'
        statically_determinate:
          $ref: '#/components/schemas/StaticallyDeterminate'
        static_contact_forces:
          $ref: '#/components/schemas/StaticContactForces'
        damping_method:
          $ref: '#/components/schemas/DampingMethodUsed'
        nonproportionality:
          $ref: '#/components/schemas/Nonproportionality'
        damped_modes:
          $ref: '#/components/schemas/DampedModes'
        speed:
          description: The request's speed v, m/s.
          type: number
          exclusiveMinimum: 0
        reference_time:
          description: t_free = (b + l_max) / v, s, when the last contact leaves the irregularity and the free vibration starts.
          type: number
          exclusiveMinimum: 0
        harmonics:
          description: The harmonics, by ascending frequency; decaying harmonics for a damped vehicle.
          type: array
          minItems: 1
          items:
            oneOf:
              - $ref: '#/components/schemas/Harmonic'
              - $ref: '#/components/schemas/DampedHarmonic'
        peak_bound:
          description: sum_h C_hp, N, per contact; no dynamic force after the passage can exceed it.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        rms:
          description: sqrt(sum_h C_hp^2 / 2), N, per contact.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        warnings:
          description: The plausibility warnings of the vehicle, the road and the speed, then lift-off after and during the passage; empty when none.
          type: array
          items:
            $ref: '#/components/schemas/Warning'
        curves:
          $ref: '#/components/schemas/Curves'
        reduction:
          $ref: '#/components/schemas/Reduction'
        cache:
          description: Whether the vehicle's decomposition was found in the cache (`hit`, no eigensolver run) or computed and cached (`miss`).
          type: string
          enum: [hit, miss]
    Reduction:
      description: |
        Present when the request asked for a `reduction`: the groups of
        modes a bridge of frequency `bridge_frequency_hz` needs, their
        equivalent oscillators, and per contact the part of `peak_bound`
        and of the mean square they carry (docs/model.md, "Equivalent
        oscillators"). A group is a set of numerically equal frequencies
        (relative 1e-9), one mode unless a frequency repeats. For a damped
        vehicle a group is a decaying mode (an index of `damped_modes`),
        c_gp its amplitude d_kp, and its equivalent oscillator the
        undamped group nearest its natural frequency abs(lambda) / (2 pi).
      type: object
      additionalProperties: false
      required: [bridge_frequency_hz, band, threshold, modes, groups, equivalent, peak_share, mean_square_share]
      properties:
        bridge_frequency_hz:
          description: The request's f_b, Hz.
          type: number
          exclusiveMinimum: 0
        band:
          description: The band used (the request's or the default 0.1).
          type: number
          minimum: 0
        threshold:
          description: The threshold used (the request's or the default 0.05).
          type: number
          minimum: 0
        modes:
          description: The kept modes, 0-based indices of `modes` (damped, of `damped_modes`), ascending; every mode of a kept group.
          type: array
          items:
            type: integer
            minimum: 0
        groups:
          description: The kept groups, by ascending frequency.
          type: array
          items:
            $ref: '#/components/schemas/ReductionGroup'
        equivalent:
          description: For each kept group and each contact, its equivalent oscillator.
          type: array
          items:
            $ref: '#/components/schemas/EquivalentAtContact'
        peak_share:
          description: Per contact, sum over the kept groups of abs(c_gp) / peak_bound[p], from 0 to 1 (1 where peak_bound is 0).
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
            maximum: 1
        mean_square_share:
          description: Per contact, sum over the kept groups of abs(c_gp)^2 / sum over all groups of abs(c_gp)^2, from 0 to 1 (1 where all are 0).
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
            maximum: 1
    ReductionGroup:
      description: One kept group of modes.
      type: object
      additionalProperties: false
      required: [modes, frequency_hz, share, in_band]
      properties:
        modes:
          description: Its modes, 0-based (damped, the one decaying mode).
          type: array
          minItems: 1
          items:
            type: integer
            minimum: 0
        frequency_hz:
          description: Its frequency, Hz (damped, Im(lambda) / (2 pi)).
          type: number
          minimum: 0
        share:
          description: sum_p abs(c_gp), N, which the threshold is applied to.
          type: number
          minimum: 0
        in_band:
          description: Whether abs(f_g - f_b) <= band f_b (else it is kept by the threshold).
          type: boolean
    EquivalentAtContact:
      description: The equivalent oscillator of a kept group seen from one contact, a mass on a spring standing on the road.
      type: object
      additionalProperties: false
      required: [mode, modes, contact, frequency_hz, mass, stiffness]
      properties:
        mode:
          description: The kept group's first mode (damped, its decaying mode), 0-based.
          type: integer
          minimum: 0
        modes:
          description: The undamped modes the oscillator sums, 0-based (one unless a frequency repeats).
          type: array
          minItems: 1
          items:
            type: integer
            minimum: 0
        contact:
          description: The contact, 0-based.
          type: integer
          minimum: 0
        frequency_hz:
          description: The oscillator's undamped frequency f_j, Hz.
          type: number
          exclusiveMinimum: 0
        mass:
          description: sum over its modes of m~_j a_jp^2, kg.
          type: number
          minimum: 0
        stiffness:
          description: sum over its modes of k~_j a_jp^2, N/m.
          type: number
          minimum: 0
    EquivalentOscillator:
      description: One group of numerically equal undamped frequencies as equivalent oscillators, one per contact (docs/model.md, "Equivalent oscillators"); for a damped vehicle too, from its undamped decomposition.
      type: object
      additionalProperties: false
      required: [modes, frequency_hz, mass, stiffness]
      properties:
        modes:
          description: Its modes, 0-based indices of `modes` (one unless a frequency repeats).
          type: array
          minItems: 1
          items:
            type: integer
            minimum: 0
        frequency_hz:
          description: The group's frequency, Hz.
          type: number
          exclusiveMinimum: 0
        mass:
          description: Per contact p, sum over its modes of m~_j a_jp^2, kg.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        stiffness:
          description: Per contact p, sum over its modes of k~_j a_jp^2, N/m.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
    SimulateResponse:
      description: |
        The response of `POST /simulate`; `potholed simulate` prints the
        same document without `cache`. `contact_forces[p][i]` is the
        tyre load of contact p at `time[i]`, N, compression positive: the
        dynamic load, or with `loads` `total` the total (static +
        dynamic; docs/api.md, "Signs and totals"); where the road's slope jumps
        (a profile knot, the ends of a half sine) with tyre damping, a
        sample at that instant takes the value just after it.
      type: object
      additionalProperties: false
      required: [vehicle_id, contacts, speed, duration, sample_rate, reference_time, time, loads, contact_forces, peak_force, peak_time, warnings, cache]
      properties:
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        contacts:
          description: m, the contacts.
          type: integer
          minimum: 1
        speed:
          description: The request's speed, m/s.
          type: number
          exclusiveMinimum: 0
        duration:
          description: The request's duration, s.
          type: number
          exclusiveMinimum: 0
        sample_rate:
          description: The request's sample rate, Hz.
          type: number
          exclusiveMinimum: 0
        reference_time:
          description: t_free = (b + l_max) / v, s; after it the forces are the sum of the harmonics of `POST /coefficients`.
          type: number
          exclusiveMinimum: 0
        time:
          description: The sample times t_i = i / sample_rate, s, from 0.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        loads:
          description: What `contact_forces` holds, as the request asked.
          type: string
          enum: [dynamic, total]
        contact_forces:
          description: Per contact, the load at each sample time, N (dynamic or total, by `loads`).
          type: array
          minItems: 1
          items:
            type: array
            minItems: 1
            items:
              type: number
        peak_force:
          description: Per contact, the largest |F_p(t_i)| of the dynamic load over the samples, N.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        peak_time:
          description: Per contact, the first sample time where `peak_force` is reached, s.
          type: array
          minItems: 1
          items:
            type: number
            minimum: 0
        static_contact_forces:
          $ref: '#/components/schemas/StaticContactForces'
        min_total_load:
          description: Per contact, the smallest total load (static + dynamic) over the samples, N; below 0 where the tyre leaves the road. Present only with the static loads.
          type: array
          minItems: 1
          items:
            type: number
        dynamic_load_coefficient:
          description: Per contact, the DLC, the rms of the dynamic load over the samples divided by the static load, dimensionless. Present only with the static loads.
          type: array
          minItems: 1
          items:
            type: number
        warnings:
          description: The plausibility warnings of the vehicle, the road and the speed, then lift-off (a total load below 0 at a sample); empty when none.
          type: array
          items:
            $ref: '#/components/schemas/Warning'
        cache:
          description: Whether the vehicle's decomposition was found in the cache.
          type: string
          enum: [hit, miss]
    ContactPositions:
      description: l, m, per contact; each contact's distance behind the leading contact (the smallest is 0).
      type: array
      minItems: 1
      items:
        type: number
        minimum: 0
    LemmaResidual:
      description: max|A^T K~ A - K_int| / max|K_int|, dimensionless. Near machine precision for a statically determinate vehicle; otherwise a property of the vehicle (docs/model.md section 2), not an error.
      type: number
      minimum: 0
    StaticallyDeterminate:
      description: lemma_residual < 1e-9 (the paper's Lemma 1 holds).
      type: boolean
    StaticContactForces:
      description: F_static = K_int S_v K^-1 (g M e), N, per contact, g = 9.80665 m/s^2. Present only when the gravity DOFs are known (always for the built-in models; for `matrices` only with `gravity_dofs`).
      type: array
      minItems: 1
      items:
        type: number
    VehicleDocument:
      allOf:
        - $ref: '#/components/schemas/DampedMembers'
      description: A cached vehicle, as `POST /vehicles` and `GET /vehicles/{id}` return it; the modal members of the compute response, then `equivalent_oscillators`. A damped vehicle adds `damping_method`, `nonproportionality` and `damped_modes`.
      type: object
      additionalProperties: false
      required:
        - vehicle_id
        - dofs
        - contacts
        - contact_positions
        - modes
        - lemma_residual
        - statically_determinate
        - equivalent_oscillators
      properties:
        equivalent_oscillators:
          description: Every group of numerically equal undamped frequencies, by ascending frequency, as an oscillator at every contact.
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/EquivalentOscillator'
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        dofs:
          description: n, the degrees of freedom.
          type: integer
          minimum: 1
        contacts:
          description: m, the contacts (axles).
          type: integer
          minimum: 1
        contact_positions:
          $ref: '#/components/schemas/ContactPositions'
        modes:
          description: The n modes, by ascending frequency.
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/Mode'
        lemma_residual:
          $ref: '#/components/schemas/LemmaResidual'
        statically_determinate:
          $ref: '#/components/schemas/StaticallyDeterminate'
        static_contact_forces:
          $ref: '#/components/schemas/StaticContactForces'
        damping_method:
          $ref: '#/components/schemas/DampingMethodUsed'
        nonproportionality:
          $ref: '#/components/schemas/Nonproportionality'
        damped_modes:
          $ref: '#/components/schemas/DampedModes'
    Liveness:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          type: string
          const: ok
    Readiness:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          type: string
          const: ready

    # ---- batches -------------------------------------------------------------
    NdjsonBatch:
      description: |
        A batch (`Content-Type: application/x-ndjson`): one request
        document of the route a line, each line ending in LF (a final CR is
        dropped, so CRLF works; the last line may lack its newline). Lines
        are numbered from 1 as they come, blank ones (only spaces, tabs and
        a CR) counted but not answered. `--max-body-bytes` bounds each line,
        `--max-batch-lines` the number of lines; the body as a whole is not
        bounded, and may be sent chunked as it is produced.
      type: string
    NdjsonAnswers:
      description: |
        The answers of a batch, one a line in input order, each ending in
        LF: the document a single request (`application/json`) of that
        line gets, or its problem document, with `"line": N` (the request
        line's number) inserted as its first member. Each line is
        described by `x-ndjson-line-schema` on its media type: the
        document without `line` is one of the route's 200 document and a
        `Problem` (whose `status` is the one the single request would have
        had). A body without the final chunk (HTTP/1.1) was cut: the batch
        failed after its last complete line.
      type: string

    # ---- problems ------------------------------------------------------------
    Problem:
      description: An RFC 9457 problem document. Every member is always present; `errors` is empty when no member is at fault (malformed JSON, a body too large, routing).
      type: object
      additionalProperties: false
      required: [type, title, status, detail, errors]
      properties:
        type:
          description: The problem type, a relative URI `/problems/<slug>` (the table in the description of this document).
          type: string
          enum:
            - /problems/malformed-json
            - /problems/bad-request
            - /problems/unauthorized
            - /problems/not-found
            - /problems/unknown-vehicle
            - /problems/method-not-allowed
            - /problems/not-acceptable
            - /problems/body-too-large
            - /problems/unsupported-media-type
            - /problems/invalid-request
            - /problems/not-symmetric
            - /problems/mass-not-positive-definite
            - /problems/stiffness-not-positive-definite
            - /problems/dimension-mismatch
            - /problems/limit-exceeded
            - /problems/ill-conditioned
            - /problems/draining
            - /problems/overloaded
            - /problems/no-convergence
            - /problems/out-of-memory
            - /problems/internal-error
        title:
          description: The type's title, the same for every instance of the type.
          type: string
        status:
          description: The HTTP status, repeated.
          type: integer
          minimum: 400
          maximum: 599
        detail:
          description: One sentence for a person (at most 255 bytes); for a member at fault it starts with its pointer.
          type: string
        errors:
          description: The members at fault, at most 16.
          type: array
          maxItems: 16
          items:
            $ref: '#/components/schemas/ProblemItem'
    ProblemItem:
      type: object
      additionalProperties: false
      required: [pointer, message]
      properties:
        pointer:
          description: RFC 6901 JSON Pointer of the member at fault in the request document; "" is the whole document.
          type: string
          pattern: ^(/([^~/]|~[01])*)*$
        message:
          description: What is wrong with it.
          type: string

    # ---- bridges -------------------------------------------------------------
    Bridge:
      description: |
        A simply supported span (docs/api.md, "POST /bridges"; MATH.md section 8):
        exactly one of `frequency_hz` and `flexural_rigidity`.
      type: object
      additionalProperties: false
      required: [span, mass_per_length]
      oneOf:
        - required: [frequency_hz]
        - required: [flexural_rigidity]
      properties:
        span:
          description: Span L, m, > 0.
          type: number
          exclusiveMinimum: 0
        mass_per_length:
          description: Mass per length mu, kg/m, > 0.
          type: number
          exclusiveMinimum: 0
        frequency_hz:
          description: First natural frequency f_1, Hz, > 0; mode n has n^2 f_1.
          type: number
          exclusiveMinimum: 0
        flexural_rigidity:
          description: Flexural rigidity EI, N m^2, > 0; 2 pi f_1 = (pi / L)^2 sqrt(EI / mu).
          type: number
          exclusiveMinimum: 0
        damping_ratio:
          description: Modal damping ratio of every mode, 0 <= zeta_b < 1; default 0.02.
          type: number
          minimum: 0
          exclusiveMaximum: 1
        modes:
          description: Modes N, an integer from 1 to 50; default 5.
          type: integer
          minimum: 1
          maximum: 50
        start:
          description: The first support's road position x_0, m (the leading contact reaches x = 0 at t = 0, and the irregularities lie where the request puts them); negative puts the irregularity on the deck. Default 0.
          type: number
        after:
          description: Seconds computed after the last contact has left the span, >= 0; default 0.
          type: number
          minimum: 0
        sample_rate:
          description: Samples per second, Hz, > 0; default 2000. The samples are t_i = t_start + i / sample_rate up to t_end.
          type: number
          exclusiveMinimum: 0
        interaction:
          description: "`uncoupled` (the span forced by the loads on the rigid road), `coupled` (the vehicle riding the deflecting deck) or `both` (the default)."
          type: string
          enum: [uncoupled, coupled, both]
        band:
          description: Relative band of a resonance, 0 <= band < 1; default 0.1 (a vehicle frequency f is listed for bridge mode n when |f - f_n| <= band f_n).
          type: number
          minimum: 0
          exclusiveMaximum: 1
        history:
          description: Whether each interaction's answer holds `time`, `quasi_static` and `midspan`; default false.
          type: boolean
    StartGrid:
      description: Evenly spaced first-support positions from `min` to `max`, both included, m, of any sign.
      type: object
      additionalProperties: false
      required: [min, max, points]
      properties:
        min:
          description: First point, m.
          type: number
        max:
          description: Last point, m, > min.
          type: number
        points:
          description: Number of points, an integer from 2 to `--max-points`.
          type: integer
          minimum: 2
    BridgeCurveRequest:
      description: The dynamic increment against speed (at the request's `start`) and against the first support's position (at the request's speed); every point is a crossing, counted against `--max-work`.
      type: object
      additionalProperties: false
      properties:
        speed:
          $ref: '#/components/schemas/Grid'
        start:
          $ref: '#/components/schemas/StartGrid'
    BridgeRequest:
      description: |
        The body of `POST /bridges` (docs/api.md, "POST /bridges"): exactly one of
        `vehicle` and `vehicle_id` (`potholed bridge` takes `vehicle` only),
        the irregularity and speed as for `POST /coefficients`, and the
        span. `frequency_tolerance` groups the harmonics listed in
        `resonances` as it groups those of `POST /coefficients`.
      type: object
      additionalProperties: false
      required: [irregularity, speed, bridge]
      oneOf:
        - required: [vehicle]
        - required: [vehicle_id]
      properties:
        vehicle:
          $ref: '#/components/schemas/Vehicle'
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        irregularity:
          description: One irregularity, or an array of them (as for `POST /coefficients`).
          oneOf:
            - $ref: '#/components/schemas/Irregularity'
            - type: array
              minItems: 1
              items:
                $ref: '#/components/schemas/Irregularity'
        speed:
          description: Speed v, m/s, from 1e-3 to 1e4.
          type: number
          minimum: 0.001
          maximum: 10000
        frequency_tolerance:
          description: As for `POST /coefficients`; default 0.01.
          type: number
          minimum: 0
        bridge:
          $ref: '#/components/schemas/Bridge'
        curves:
          $ref: '#/components/schemas/BridgeCurveRequest'
    BridgeSmoothRoad:
      description: The same crossing with no irregularity (uncoupled, the static loads moving at speed v; coupled, the vehicle riding the deflecting deck on a flat road).
      type: object
      additionalProperties: false
      required: [midspan_deflection, dynamic_increment]
      properties:
        midspan_deflection:
          description: Its largest midspan deflection, m, downward positive.
          type: number
        dynamic_increment:
          description: Its dynamic increment.
          type: number
    BridgeInteraction:
      description: One interaction's crossing.
      type: object
      additionalProperties: false
      required: [midspan_deflection, static_midspan_deflection, dynamic_increment, peak_time, smooth_road]
      properties:
        midspan_deflection:
          description: delta_dyn, the largest sampled midspan deflection, m, downward positive.
          type: number
        static_midspan_deflection:
          description: delta_static, the largest sampled quasi-static midspan deflection (the static loads alone at their positions), m.
          type: number
        dynamic_increment:
          description: (delta_dyn - delta_static) / delta_static (the paper's eq. 1).
          type: number
        peak_time:
          description: The first sample of delta_dyn, s.
          type: number
        smooth_road:
          $ref: '#/components/schemas/BridgeSmoothRoad'
        steps:
          description: "`coupled` only: the integrator's steps, both crossings."
          type: integer
          minimum: 0
        time:
          description: With `history`, the sample times, s.
          type: array
          items:
            type: number
        quasi_static:
          description: With `history`, the quasi-static midspan deflection at each sample, m.
          type: array
          items:
            type: number
        midspan:
          description: With `history`, the midspan deflection at each sample, m, downward positive.
          type: array
          items:
            type: number
    BridgeResonance:
      description: One bridge mode and the vehicle harmonics within `band` of its frequency.
      type: object
      additionalProperties: false
      required: [mode, frequency_hz, harmonics]
      properties:
        mode:
          description: The bridge mode n, from 1.
          type: integer
          minimum: 1
        frequency_hz:
          description: Its frequency f_n, Hz.
          type: number
        harmonics:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [harmonic, frequency_hz, coefficients]
            properties:
              harmonic:
                description: The harmonic's index in the `harmonics` of `POST /coefficients` for the same vehicle, road, speed and tolerance, 0-based.
                type: integer
                minimum: 0
              frequency_hz:
                description: Its frequency, Hz (a damped vehicle's damped frequency).
                type: number
              decay_rate:
                description: A damped vehicle's decay rate, 1/s.
                type: number
              damping_ratio:
                description: A damped vehicle's damping ratio.
                type: number
              coefficients:
                description: Per contact, C_hp at the request's speed, N, as `POST /coefficients` gives them.
                type: array
                items:
                  type: number
    BridgeCurve:
      description: One curve of dynamic increments, one array per interaction computed.
      type: object
      additionalProperties: false
      required: [values]
      properties:
        values:
          description: The grid's points (m/s for speed, m for start).
          type: array
          items:
            type: number
        uncoupled:
          type: array
          items:
            type: number
        coupled:
          type: array
          items:
            type: number
    BridgeResult:
      description: The span and its crossing.
      type: object
      additionalProperties: false
      required: [flexural_rigidity, frequencies_hz, t_start, t_end, samples, resonances]
      properties:
        flexural_rigidity:
          description: EI, N m^2 (given, or from `frequency_hz`).
          type: number
        frequencies_hz:
          description: The N bridge frequencies n^2 f_1, Hz.
          type: array
          items:
            type: number
        t_start:
          description: min(0, start / v), s.
          type: number
        t_end:
          description: (start + span + l_max) / v + after, s.
          type: number
        samples:
          description: The samples of the crossing.
          type: integer
          minimum: 1
        uncoupled:
          $ref: '#/components/schemas/BridgeInteraction'
        coupled:
          $ref: '#/components/schemas/BridgeInteraction'
        resonances:
          type: array
          items:
            $ref: '#/components/schemas/BridgeResonance'
        curves:
          type: object
          additionalProperties: false
          properties:
            speed:
              $ref: '#/components/schemas/BridgeCurve'
            start:
              $ref: '#/components/schemas/BridgeCurve'
    BridgeResponse:
      description: |
        The response of `POST /bridges`; `potholed bridge` prints the same
        document without `cache`. The warnings are the crossing's (the
        vehicle's, the road's, the speed's, `bridge-resonance`), then the
        lift-off warnings of the coefficients at the request's speed.
      type: object
      additionalProperties: false
      required: [vehicle_id, contacts, speed, static_contact_forces, warnings, bridge, cache]
      properties:
        vehicle_id:
          $ref: '#/components/schemas/VehicleId'
        contacts:
          description: Number of contacts m.
          type: integer
          minimum: 1
        speed:
          description: Speed v, m/s.
          type: number
        static_contact_forces:
          description: Per contact, the static tyre load, N.
          type: array
          items:
            type: number
        warnings:
          type: array
          items:
            $ref: '#/components/schemas/Warning'
        bridge:
          $ref: '#/components/schemas/BridgeResult'
        cache:
          description: Whether the decomposition came from the cache.
          type: string
          enum: [hit, miss]
    StudyRequest:
      description: |
        The body of `POST /studies` (docs/api.md, "POST /studies"): the
        undamped `vehicle` (not `vehicle_id`), the irregularity, speed and
        `frequency_tolerance` (checked, without effect: the per-mode
        outputs group numerically equal frequencies only) as for `POST
        /coefficients`, and the study. No `curves`.
      type: object
      additionalProperties: false
      required: [vehicle, irregularity, speed, study]
      properties:
        vehicle:
          $ref: '#/components/schemas/Vehicle'
        irregularity:
          description: One irregularity, or an array of them (as for `POST /coefficients`).
          oneOf:
            - $ref: '#/components/schemas/Irregularity'
            - type: array
              minItems: 1
              items:
                $ref: '#/components/schemas/Irregularity'
        speed:
          description: Speed v, m/s, from 1e-3 to 1e4.
          type: number
          minimum: 0.001
          maximum: 10000
        frequency_tolerance:
          description: Checked as for `POST /coefficients`; no effect on the answer.
          type: number
          minimum: 0
        study:
          $ref: '#/components/schemas/Study'
        reduction:
          $ref: '#/components/schemas/ReductionRequest'
    Study:
      description: |
        The members varied and their values: `values` as given, or a grid
        from `min` to `max` (both included) of `points` values, evenly
        spaced (`linear`, the default) or evenly spaced in the logarithm
        (`log`, min > 0). Every pointer takes each value at once.
      type: object
      additionalProperties: false
      required: [pointers]
      oneOf:
        - required: [values]
        - required: [min, max, points]
      properties:
        pointers:
          description: JSON Pointers (RFC 6901) into the request, each naming a number inside `/vehicle` ("/vehicle/axles/1/suspension_stiffness", "/vehicle/mass/0/0"); at most 16.
          type: array
          minItems: 1
          maxItems: 16
          items:
            type: string
            pattern: '^/vehicle/'
        values:
          description: The values, 1 to --max-points.
          type: array
          minItems: 1
          items:
            type: number
        min:
          type: number
        max:
          description: Greater than min.
          type: number
        points:
          description: 2 to --max-points.
          type: integer
          minimum: 2
        scale:
          type: string
          enum: [linear, log]
          default: linear
    StudyResponse:
      description: |
        Per value (the outer index of every array but `pointers`), the
        vehicle at that value: its id, its mode frequencies in ascending
        order (index j is the j-th lowest mode, not a tracked one), for each
        mode its group (the index of the first mode of its group of
        numerically equal frequencies, relative 1e-9: j itself for a simple
        frequency), per mode and contact the load coefficient abs(c_jp),
        N (a repeated frequency: abs(c_gp) of its group in the group's
        first row, 0 in its other rows, since a single mode's share depends
        on the basis), per contact `peak_bound` and `rms`, N, the static
        loads, N (null for a `matrices` vehicle without `gravity_dofs`),
        and the warnings of `POST /coefficients` for that vehicle; with a
        `reduction` in the request, each value's reduction for the bridge,
        as `POST /coefficients` answers it. `cache` (the daemon only) says
        for each value whether its decomposition came from the cache.
      type: object
      additionalProperties: false
      required: [pointers, values, contacts, speed, vehicle_ids, frequencies_hz, groups, mode_coefficients, peak_bound, rms, static_contact_forces, warnings]
      properties:
        pointers:
          type: array
          items:
            type: string
        values:
          type: array
          items:
            type: number
        contacts:
          description: Number of contacts m.
          type: integer
          minimum: 1
        speed:
          description: Speed v, m/s.
          type: number
        vehicle_ids:
          type: array
          items:
            $ref: '#/components/schemas/VehicleId'
        frequencies_hz:
          type: array
          items:
            type: array
            items:
              type: number
        groups:
          type: array
          items:
            type: array
            items:
              type: integer
              minimum: 0
        mode_coefficients:
          type: array
          items:
            type: array
            items:
              type: array
              items:
                type: number
                minimum: 0
        peak_bound:
          type: array
          items:
            type: array
            items:
              type: number
        rms:
          type: array
          items:
            type: array
            items:
              type: number
        static_contact_forces:
          type: array
          items:
            oneOf:
              - type: array
                items:
                  type: number
              - type: 'null'
        warnings:
          type: array
          items:
            type: array
            items:
              $ref: '#/components/schemas/Warning'
        reduction:
          type: array
          items:
            $ref: '#/components/schemas/Reduction'
        cache:
          type: array
          items:
            type: string
            enum: [hit, miss]
