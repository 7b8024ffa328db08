// api: the daemon's HTTP API, same origin only (the page's CSP allows
// nothing else), with the bearer token when the daemon asks for one.

let token = null;

export function setToken(t) {
  token = t || null;
}

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem?.detail ?? `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

// POST (or GET when body is undefined) path; returns the parsed JSON, or
// the text for other types; throws ApiError with the problem document.
export async function call(path, body, { accept, method } = {}) {
  const headers = {};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  if (accept) headers.Accept = accept;
  if (token) headers.Authorization = `Bearer ${token}`;
  const r = await fetch(path, {
    method: method ?? (body === undefined ? 'GET' : 'POST'),
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
    cache: 'no-store',
    credentials: 'omit',
  });
  const type = r.headers.get('Content-Type') ?? '';
  if (!r.ok) {
    let problem = null;
    if (/json/.test(type)) {
      try {
        problem = await r.json();
      } catch {
        problem = null;
      }
    }
    throw new ApiError(r.status, problem);
  }
  if (/^application\/json/.test(type)) return r.json();
  return r.text();
}

// POST /coefficients: body is a request document; a `reduction` member
// ({bridge_frequency_hz, band, threshold}) goes to the daemon as it is,
// and the answer's `reduction` (the kept modes, their equivalent
// oscillators, the shares of peak_bound and of the mean square) comes back
// in the parsed document (docs/api.md, "Reduction for a bridge").  With
// { accept: 'text/csv' } the answer is the CSV table's text, which has no
// reduction.
export function coefficients(body, { accept } = {}) {
  return call('/coefficients', body, { accept });
}

// GET /vehicles/{id}: the vehicle document, its equivalent_oscillators
// included.
export function vehicle(id) {
  return call(`/vehicles/${encodeURIComponent(id)}`);
}

// POST /bridges: a span crossed after the irregularity (docs/api.md,
// "Bridges"). body is a bridge request document; with { accept:
// 'text/csv' } the answer is the CSV table's text.
export function bridge(body, { accept } = {}) {
  return call('/bridges', body, { accept });
}

// POST /studies: a parameter study, the vehicle's modes and loads at each
// value of the members it varies (docs/api.md, "POST /studies"). body is a
// study request document; with { accept: 'text/csv' } the answer is the
// CSV table's text.
export function study(body, { accept } = {}) {
  return call('/studies', body, { accept });
}

// What this daemon offers beyond the coefficients, read from its own
// openapi.yaml: CSV, POST /simulate, the bridges and the damping members.
export function featuresOf(spec) {
  return {
    simulate: /^ {2}\/simulate:\s*$/m.test(spec),
    bridges: /^ {2}\/bridges:\s*$/m.test(spec),
    damping: /\bsuspension_damping\b/.test(spec),
    csv: /text\/csv/.test(spec),
    reduction: /\bbridge_frequency_hz\b/.test(spec),
  };
}
