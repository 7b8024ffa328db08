// bridge-panel: the bridge tab.  A span crossed after the scenario's road
// (POST /bridges, docs/bridges.md): the form of the span at the top, then
// the midspan deflection in time, the dynamic increments, the resonances
// and the DI against speed and against the approach distance.  It reads
// the scenario's vehicles from ctx.last (context.js) and hands its answer
// to the spectrum panel as ctx.bridge.  Every number shown is the API's.

import './bridge-panel.css';
import { h, field, select, fmt } from './dom.js';
import { ctx } from './context.js';
import { bridge, ApiError } from './api.js';
import { FieldMap, numberOf } from './request.js';
import { plot, clearPlots, redrawIn } from './plots.js';
import { units, speedField } from './units.js';
import { csvButton } from './export.js';

// examples/bridge-half-car.json: MATH.md section 8's first row.
const EXAMPLE = {
  vehicle: {
    model: 'rigid_body', mass: 3.6e4, pitch_inertia: 1.44e5,
    axles: [
      { position: 1.5, unsprung_mass: 2e3, suspension_stiffness: 4e6, tire_stiffness: 1.2e7, suspension_damping: 2e4, tire_damping: 1e3 },
      { position: -1.5, unsprung_mass: 2e3, suspension_stiffness: 4e6, tire_stiffness: 1.2e7, suspension_damping: 2e4, tire_damping: 1e3 },
    ],
  },
  irregularity: { shape: 'cosine', depth: 0.02, width: 0.6, offset: 0 },
  speed: 20,
  bridge: { span: 10, frequency_hz: 14, mass_per_length: 1e4, damping_ratio: 0.02, modes: 5, start: 2 },
};

// The form's defaults: the example's span, and curve grids that fit the
// default daemon's --max-work (5e6) with both interactions.  Every point
// of a curve is a crossing of its own, and a coupled crossing of this span
// (5 modes, up to 350 Hz) costs about 5e5: nine crossings in all.
const DEFAULTS = {
  vehicle: 'A', span: '10', mu: '10000', given: 'frequency', f1: '14', ei: '', zeta: '0.02', modes: '5',
  start: '2', interaction: 'both', band: '0.1', rate: '2000',
  sp: [10, 30, '5'], st: ['-2', '6', '3'],
};

const KINDS = ['uncoupled', 'coupled'];
const KIND_LABEL = { uncoupled: 'Uncoupled', coupled: 'Coupled' };
const MM = (v) => v * 1000; // the page shows deflections in mm

export function mount(root) {
  root.classList.add('bridge-panel');
  root.dataset.state = 'idle';
  root.dataset.generation = '0';

  // ---- the form -----------------------------------------------------------

  const f = {
    vehicle: select('Vehicle', [['A', 'A']], 'A'),
    span: field('Span L', { unit: 'm', value: DEFAULTS.span }),
    mu: field('Mass per length', { unit: 'kg/m', value: DEFAULTS.mu }),
    given: select('Stiffness given as', [['frequency', 'first frequency f1'], ['rigidity', 'flexural rigidity EI']], DEFAULTS.given),
    f1: field('First frequency f1', { unit: 'Hz', value: DEFAULTS.f1 }),
    ei: field('Flexural rigidity EI', { unit: 'N m^2', value: DEFAULTS.ei }),
    zeta: field('Damping ratio', { value: DEFAULTS.zeta, help: 'every mode' }),
    modes: field('Modes', { value: DEFAULTS.modes, inputmode: 'numeric', help: '1 to 50' }),
    start: field('Start', { unit: 'm', value: DEFAULTS.start, help: 'approach distance: the road\'s origin to the first support' }),
    interaction: select('Interaction', [['both', 'both'], ['uncoupled', 'uncoupled'], ['coupled', 'coupled']], DEFAULTS.interaction),
    band: field('Resonance band', { value: DEFAULTS.band, help: 'relative: 0.1 is 10 %' }),
    rate: field('Sample rate', { unit: 'Hz', value: DEFAULTS.rate }),
    spMin: speedField('DI vs speed: from'),
    spMax: speedField('DI vs speed: to'),
    spPoints: field('DI vs speed: points', { inputmode: 'numeric', value: DEFAULTS.sp[2] }),
    stMin: field('DI vs start: from', { unit: 'm', value: DEFAULTS.st[0] }),
    stMax: field('DI vs start: to', { unit: 'm', value: DEFAULTS.st[1] }),
    stPoints: field('DI vs start: points', { inputmode: 'numeric', value: DEFAULTS.st[2] }),
  };
  f.spMin.set(DEFAULTS.sp[0]);
  f.spMax.set(DEFAULTS.sp[1]);
  f.vehicle.input.dataset.role = 'bridge-vehicle';
  for (const [k, x] of Object.entries(f)) x.wrap.dataset.field = k;
  // Only the stiffness chosen is shown, and only it is sent.
  const showGiven = () => {
    const freq = f.given.input.value === 'frequency';
    f.f1.wrap.hidden = !freq;
    f.ei.wrap.hidden = freq;
  };
  f.given.input.addEventListener('change', showGiven);
  showGiven();

  const formError = h('span', { class: 'error', 'data-role': 'error' });
  const curvesError = h('span', { class: 'error', 'data-role': 'error' });
  const statusLine = h('p', { class: 'help small', role: 'status', dataset: { role: 'bridge-status' } });
  const computeButton = h('button', { type: 'submit', class: 'primary' }, 'Compute the bridge');
  const exampleButton = h('button', { type: 'button', dataset: { role: 'bridge-example' } },
    'Example: the paper\'s half car with dampers over a 10 m span');
  const form = h('form', { class: 'bridge-form', novalidate: true, 'aria-label': 'The bridge' },
    h('p', { class: 'note' }, 'A simply supported span after the road of the scenario: the vehicle enters it at the start position, at the scenario\'s speed. Deflections are positive downward.'),
    h('div', { class: 'bridge-grid' }, [f.vehicle, f.span, f.mu, f.given, f.f1, f.ei, f.zeta, f.modes, f.start, f.interaction, f.band, f.rate].map((x) => x.wrap)),
    h('div', { class: 'bridge-grid' }, [f.spMin, f.spMax, f.spPoints, f.stMin, f.stMax, f.stPoints].map((x) => x.wrap)),
    h('p', { class: 'help' }, 'Each point of a curve is a whole crossing; the server bounds the work of one request, so ask for few points with both interactions (many more with one).'),
    formError, curvesError,
    h('div', { class: 'actions' }, computeButton, exampleButton),
    statusLine);
  // Not a live region: the status line says when the results change.
  const results = h('div', { class: 'bridge-results' });
  root.append(form, results);

  // ---- state ----------------------------------------------------------------

  let generation = 0;
  let shown = false; // a result was shown (the fragment remembers it)
  let pending = false; // compute after the next 'computed' event
  let last = null; // {body, answer} of the last answer shown
  let ownProblem = false; // the page's problem box holds our refusal

  const setState = (s) => {
    root.dataset.state = s;
  };
  const note = (text) => {
    clearPlots(results);
    results.replaceChildren(h('p', { class: 'note', dataset: { role: 'bridge-note' } }, text));
  };
  note('Compute the scenario, then the bridge: the vehicle of the scenario crosses the span after its road.');

  const runs = () => ctx.last?.runs ?? [];
  const chosenRun = () => runs().find((r) => r.name === f.vehicle.input.value) ?? runs()[0] ?? null;

  // The fleet's names in the select; a vehicle that left it falls back to A.
  function refreshVehicles() {
    const names = runs().map((r) => r.name);
    const want = f.vehicle.input.value;
    f.vehicle.input.replaceChildren(...(names.length ? names : ['A']).map((n) => h('option', { value: n }, n)));
    f.vehicle.input.value = names.includes(want) ? want : (names.includes('A') ? 'A' : names[0] ?? 'A');
  }

  // Why no bridge can be computed for run, or null.
  function missing(run) {
    if (!run) return 'The scenario has not been computed (or the server refused it): the bridge needs its vehicle, road and speed.';
    const v = run.body.vehicle;
    if (v?.model === 'matrices' && !v.gravity_dofs) {
      return `Vehicle ${run.name} is given as matrices without gravity DOFs: the bridge needs its static tyre loads (add gravity_dofs).`;
    }
    return null;
  }

  // ---- the request ----------------------------------------------------------

  function buildRequest(run) {
    const map = new FieldMap();
    const b = run.body;
    const body = { vehicle: b.vehicle, irregularity: b.irregularity, speed: b.speed };
    if (b.frequency_tolerance !== undefined) body.frequency_tolerance = b.frequency_tolerance;
    const add = (target, key, fl, pointer, read = (x) => numberOf(x.input.value)) => {
      map.add(pointer, fl);
      const val = read(fl);
      if (val !== undefined) target[key] = val;
    };
    map.add('/bridge', { input: null, error: formError });
    const br = {};
    add(br, 'span', f.span, '/bridge/span');
    add(br, 'mass_per_length', f.mu, '/bridge/mass_per_length');
    if (f.given.input.value === 'frequency') add(br, 'frequency_hz', f.f1, '/bridge/frequency_hz');
    else add(br, 'flexural_rigidity', f.ei, '/bridge/flexural_rigidity');
    add(br, 'damping_ratio', f.zeta, '/bridge/damping_ratio');
    add(br, 'modes', f.modes, '/bridge/modes');
    add(br, 'start', f.start, '/bridge/start');
    add(br, 'sample_rate', f.rate, '/bridge/sample_rate');
    add(br, 'interaction', f.interaction, '/bridge/interaction', (x) => x.input.value);
    add(br, 'band', f.band, '/bridge/band');
    br.history = true;
    body.bridge = br;
    map.add('/curves', { input: null, error: curvesError });
    const grid = (name, min, max, points, read) => {
      const g = {};
      map.add(`/curves/${name}`, min);
      add(g, 'min', min, `/curves/${name}/min`, read);
      add(g, 'max', max, `/curves/${name}/max`, read);
      add(g, 'points', points, `/curves/${name}/points`);
      return Object.keys(g).length ? g : null;
    };
    const curves = {};
    const sp = grid('speed', f.spMin, f.spMax, f.spPoints, (x) => x.read());
    const st = grid('start', f.stMin, f.stMax, f.stPoints);
    if (sp) curves.speed = sp;
    if (st) curves.start = st;
    if (Object.keys(curves).length) body.curves = curves;
    return { body, map };
  }

  function clearErrors() {
    for (const el of root.querySelectorAll('[data-role="error"]')) el.textContent = '';
    for (const el of root.querySelectorAll('[aria-invalid="true"]')) el.removeAttribute('aria-invalid');
    if (ownProblem) {
      // The page's problem box holds our last refusal: it is stale now.
      const box = document.getElementById('problem');
      if (box) {
        box.replaceChildren();
        box.hidden = true;
      }
      ownProblem = false;
    }
  }

  async function compute() {
    const gen = ++generation;
    pending = false;
    clearErrors();
    refreshVehicles();
    const run = chosenRun();
    const why = missing(run);
    if (why) {
      statusLine.textContent = '';
      note(why);
      setState('note');
      root.dataset.generation = String(gen);
      return;
    }
    const { body, map } = buildRequest(run);
    setState('busy');
    computeButton.disabled = true;
    statusLine.textContent = `Computing the crossing of vehicle ${run.name}...`;
    const t0 = performance.now();
    let answer = null;
    let failure = null;
    try {
      answer = await bridge(body);
    } catch (e) {
      failure = e;
    }
    if (gen !== generation) return; // a newer computation is on its way
    computeButton.disabled = false;
    if (answer) {
      last = { body, answer, run: run.name };
      shown = true;
      render();
      ctx.bridge = answer;
      ctx.emit('bridge', answer);
      statusLine.textContent = `Vehicle ${run.name}: computed in ${Math.round(performance.now() - t0)} ms.`;
      setState('done');
    } else {
      last = null;
      ctx.bridge = null;
      ctx.emit('bridge', null);
      const status = failure instanceof ApiError ? failure.status : 0;
      ctx.showProblem('Bridge', failure instanceof ApiError ? failure.problem : { title: 'The server could not be reached', detail: String(failure?.message ?? failure) }, map, status);
      ownProblem = true;
      const detail = failure instanceof ApiError ? failure.problem?.detail ?? failure.problem?.title : null;
      statusLine.textContent = '';
      note(`The server refused the bridge${detail ? `: ${detail}` : ''}. The messages are by the fields and above the tabs.`);
      root.querySelector('[aria-invalid="true"]')?.focus();
      setState('error');
    }
    root.dataset.generation = String(gen);
    ctx.share.update();
  }

  // ---- the results ------------------------------------------------------------

  function render() {
    clearPlots(results);
    results.replaceChildren();
    if (!last) return;
    const { body, answer } = last;
    const b = answer.bridge;
    const kinds = KINDS.filter((k) => b[k]);
    const head = h('p', { class: 'bridge-summary' },
      `Vehicle ${last.run} at ${fmt(units.show(answer.speed))} ${units.speed} over a ${fmt(body.bridge.span)} m span starting at ${fmt(body.bridge.start ?? 0)} m. `,
      `Bridge frequencies: ${b.frequencies_hz.map((x, n) => `mode ${n + 1} ${fmt(x)} Hz`).join(', ')}; EI = ${fmt(b.flexural_rigidity)} N m^2.`);
    results.append(head);

    // The midspan deflection in time.
    const hist = b[kinds[0]];
    if (hist?.time) {
      const curves = kinds.map((k) => ({ label: `${KIND_LABEL[k]} (mm)`, y: b[k].midspan.map(MM), color: k === 'uncoupled' ? 0 : 1 }));
      curves.push({ label: 'Quasi-static (mm)', y: hist.quasi_static.map(MM), color: 2, dash: true });
      const st = MM(hist.static_midspan_deflection);
      curves.push({ label: 'Static (mm)', y: hist.time.map(() => st), color: 6, dash: [2, 3] });
      const box = h('div', { class: 'bridge-plot-wide' });
      results.append(box);
      plot(box, {
        name: 'bridge-history', title: 'Midspan deflection in time', xLabel: 't (s)',
        yLabel: 'Deflection, downward (mm)', x: hist.time, curves, noLog: true,
        // When the first axle comes onto the span and leaves it.
        vlines: [[(body.bridge.start ?? 0) / answer.speed, 'first axle on'], [((body.bridge.start ?? 0) + body.bridge.span) / answer.speed, 'first axle off']]
          .filter(([x]) => x > b.t_start && x < b.t_end).map(([x, label]) => ({ x, label })),
      });
    }

    // The dynamic increments.
    results.append(h('h3', { id: `${root.id}-di-title` }, 'Peak midspan deflection and dynamic increment DI = (peak - static) / static'),
      h('div', { class: 'scroll' }, h('table', { class: 'data', 'aria-labelledby': `${root.id}-di-title`, dataset: { table: 'bridge-di' } },
      h('thead', {}, h('tr', {}, ['Interaction', 'Peak deflection (mm)', 'Static deflection (mm)', 'DI', 'Peak at t (s)',
        'Smooth road: peak (mm)', 'Smooth road: DI'].map((c) => h('th', { scope: 'col' }, c)))),
      h('tbody', {}, kinds.map((k) => {
        const r = b[k];
        return h('tr', { dataset: { interaction: k } },
          h('th', { scope: 'row' }, KIND_LABEL[k]),
          h('td', { dataset: { col: 'peak' } }, fmt(MM(r.midspan_deflection))),
          h('td', { dataset: { col: 'static' } }, fmt(MM(r.static_midspan_deflection))),
          h('td', { dataset: { col: 'di' } }, fmt(r.dynamic_increment)),
          h('td', { dataset: { col: 'peak-time' } }, fmt(r.peak_time)),
          h('td', { dataset: { col: 'smooth-peak' } }, fmt(MM(r.smooth_road.midspan_deflection))),
          h('td', { dataset: { col: 'smooth-di' } }, fmt(r.smooth_road.dynamic_increment)));
      })))));
    if (b.coupled?.steps !== undefined) {
      results.append(h('p', { class: 'help small' }, `The coupled crossing took ${b.coupled.steps} integrator steps.`));
    }

    // The resonances.
    const band = typeof body.bridge.band === 'number' ? body.bridge.band : 0.1;
    const contacts = answer.contacts;
    const damped = b.resonances.some((r) => r.harmonics.some((x) => 'damping_ratio' in x));
    const rhead = ['Bridge mode', 'Frequency (Hz)', 'Vehicle harmonic', 'Its frequency (Hz)',
      ...(damped ? ['Its damping ratio'] : []),
      ...Array.from({ length: contacts }, (_, p) => `Coefficient, contact ${p + 1} (N)`)];
    const rrows = b.resonances.flatMap((r) => {
      const mode = [h('th', { scope: 'row' }, `mode ${r.mode}`), h('td', {}, fmt(r.frequency_hz))];
      if (!r.harmonics.length) {
        return [h('tr', { dataset: { mode: r.mode } }, mode,
          h('td', { colspan: rhead.length - 2, class: 'none' }, `no vehicle frequency within ${fmt(band * 100)} % of it`))];
      }
      return r.harmonics.map((x) => h('tr', { dataset: { mode: r.mode, harmonic: x.harmonic + 1 } }, mode.map((c) => c.cloneNode(true)),
        h('td', {}, `h${x.harmonic + 1}`), h('td', {}, fmt(x.frequency_hz)),
        damped ? h('td', {}, fmt(x.damping_ratio ?? null)) : null,
        Array.from({ length: contacts }, (_, p) => h('td', {}, fmt(x.coefficients?.[p] ?? null)))));
    });
    results.append(h('h3', { id: `${root.id}-res-title` }, `Resonances: the vehicle harmonics within ${fmt(band * 100)} % of each bridge frequency (their coefficients at this speed)`),
      h('div', { class: 'scroll' }, h('table', { class: 'data', 'aria-labelledby': `${root.id}-res-title`, dataset: { table: 'bridge-resonances' } },
      h('thead', {}, h('tr', {}, rhead.map((c) => h('th', { scope: 'col' }, c)))),
      h('tbody', {}, rrows))));

    // DI against speed and against the approach distance.
    const plots = h('div', { class: 'bridge-plots' });
    results.append(plots);
    const di = (k) => b[k].dynamic_increment;
    if (b.curves?.speed) {
      const c = b.curves.speed;
      plot(plots, {
        name: 'bridge-di-speed', title: 'Dynamic increment against speed', xLabel: units.label('v'), yLabel: 'DI (1)',
        x: units.showAll(c.values), curves: kinds.map((k, i) => ({ label: KIND_LABEL[k], y: c[k], marker: di(k), color: i, dash: i > 0 })),
        markerX: units.show(answer.speed), noLog: true,
      });
    }
    if (b.curves?.start) {
      const c = b.curves.start;
      plot(plots, {
        name: 'bridge-di-start', title: 'Dynamic increment against the approach distance', xLabel: 'start of the span (m)', yLabel: 'DI (1)',
        x: c.values, curves: kinds.map((k, i) => ({ label: KIND_LABEL[k], y: c[k], marker: di(k), color: i, dash: i > 0 })),
        markerX: typeof body.bridge.start === 'number' ? body.bridge.start : 0, noLog: true,
      });
    }
    if (!b.curves) results.append(h('p', { class: 'note' }, 'No DI curves: give the speed or start grids above to draw them.'));

    // The warnings.
    if (answer.warnings?.length) {
      results.append(h('h3', {}, 'Warnings'), h('ul', { class: 'warnings', dataset: { role: 'bridge-warnings' } },
        answer.warnings.map((w) => h('li', { dataset: { code: w.code ?? '' } }, w.message ?? String(w)))));
    }

    // The API's own CSV: the history (no curves) and the curves.
    const onError = (e) => ctx.showProblem('Bridge CSV', e instanceof ApiError ? e.problem : null, null, e.status);
    const noCurves = { ...body };
    delete noCurves.curves; // without curves the API writes the history table
    results.append(h('div', { class: 'actions' },
      csvButton('Deflection history (CSV)', 'potholed-bridge-history.csv', () => bridge(noCurves, { accept: 'text/csv' }), onError),
      body.curves ? csvButton('DI curves (CSV)', 'potholed-bridge-curves.csv', () => bridge(body, { accept: 'text/csv' }), onError) : null));
  }

  // ---- events -------------------------------------------------------------

  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    compute();
  });

  function fill(s) {
    const set = (fl, v) => {
      if (v !== undefined && v !== null) fl.input.value = String(v);
    };
    if (s.vehicle) {
      // The fleet may not be computed yet: keep the name until it is.
      if (![...f.vehicle.input.options].some((o) => o.value === s.vehicle)) f.vehicle.input.append(h('option', { value: s.vehicle }, s.vehicle));
      f.vehicle.input.value = s.vehicle;
    }
    set(f.span, s.span);
    set(f.mu, s.mu);
    if (s.given === 'frequency' || s.given === 'rigidity') f.given.input.value = s.given;
    set(f.f1, s.f1);
    set(f.ei, s.ei);
    set(f.zeta, s.zeta);
    set(f.modes, s.modes);
    set(f.start, s.start);
    if (KINDS.includes(s.interaction) || s.interaction === 'both') f.interaction.input.value = s.interaction;
    set(f.band, s.band);
    set(f.rate, s.rate);
    if (Array.isArray(s.sp)) {
      f.spMin.set(s.sp[0]);
      f.spMax.set(s.sp[1]);
      set(f.spPoints, s.sp[2]);
    }
    if (Array.isArray(s.st)) [f.stMin.input.value, f.stMax.input.value, f.stPoints.input.value] = s.st.map((v) => String(v ?? ''));
    showGiven();
  }

  exampleButton.addEventListener('click', async () => {
    const ex = EXAMPLE.bridge;
    fill({
      ...DEFAULTS, vehicle: 'A', span: ex.span, mu: ex.mass_per_length, given: 'frequency', f1: ex.frequency_hz,
      zeta: ex.damping_ratio, modes: ex.modes, start: ex.start,
    });
    // The scenario's 'computed' event computes the bridge with this form.
    pending = true;
    await ctx.loadScenario({ vehicles: [{ vehicle: EXAMPLE.vehicle }], road: EXAMPLE.irregularity, speed: EXAMPLE.speed });
    if (pending) {
      // The scenario was refused: no 'computed' came.
      pending = false;
      compute();
    }
  });

  ctx.on('computed', () => {
    refreshVehicles();
    // A changed scenario: the bridge shown is recomputed for it.
    if (pending || shown) compute();
  });
  // A scenario the server refused leaves no vehicle to cross the span.
  const resultsBox = document.getElementById('results');
  if (resultsBox) {
    new MutationObserver(() => {
      if (!ctx.last && document.body.dataset.state === 'error' && (shown || last)) {
        last = null;
        note(missing(null));
        setState('note');
      }
    }).observe(resultsBox, { attributes: true, attributeFilter: ['data-generation'] });
  }
  units.onChange(() => {
    if (last) render();
  });
  // The charts have a fixed width: drawn again when the panel's changes
  // (a window turned or resized), once a frame at most.
  let resizing = false;
  new ResizeObserver(() => {
    if (resizing) return;
    resizing = true;
    window.requestAnimationFrame(() => {
      resizing = false;
      if (!root.hidden) redrawIn(results);
    });
  }).observe(results);

  ctx.share.register('bridge', {
    get() {
      return {
        vehicle: f.vehicle.input.value, span: f.span.input.value, mu: f.mu.input.value, given: f.given.input.value,
        f1: f.f1.input.value, ei: f.ei.input.value, zeta: f.zeta.input.value, modes: f.modes.input.value,
        start: f.start.input.value, interaction: f.interaction.input.value, band: f.band.input.value, rate: f.rate.input.value,
        sp: [f.spMin.read() ?? '', f.spMax.read() ?? '', f.spPoints.input.value],
        st: [f.stMin.input.value, f.stMax.input.value, f.stPoints.input.value],
        shown,
      };
    },
    set(s) {
      if (!s || typeof s !== 'object') return;
      fill(s);
      // The page computes the scenario next; the bridge follows it.
      if (s.shown) pending = true;
    },
  });
}
