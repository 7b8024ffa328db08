// The core cases: the page, the vehicle form, errors, the road, keyboard,
// the token, the time history and damping.

import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  SRC, opt, target, Failure, check, near, api, open, settled, generation, load,
  plotData, at, checkPlots, readout, fieldError, lastPost, paperCase, showTab, unlabelled,
} from '../lib.mjs';

export const CASES = {
  // The page loads under its CSP with no error and draws the default preset.
  async load(browser) {
    const { ctx, page, w } = await open(browser);
    const { resp, st } = await load(page);
    const csp = resp.headers()['content-security-policy'] ?? '';
    check(/default-src 'self'/.test(csp) && !/unsafe-inline|unsafe-eval/.test(csp), `CSP is ${csp}`);
    check(st === 'done', `state ${st}: ${await page.textContent('#status')}`);
    const pd = await plotData(page, 'c1-coef-bv');
    check(pd && pd.drawn, 'the default preset drew no plot');
    // Every control has a label (or a name of its own).
    const bare = await unlabelled(page);
    check(bare.length === 0, `controls without a label: ${bare.join(' | ')}`);
    await page.waitForTimeout(200);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return 'no console error, no failed request, every control labelled';
  },

  // The half car: the paper's vehicle, four plots per contact equal to the
  // API's numbers, hover read-outs, and a screenshot.
  async half_car(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'half-car');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    const req = lastPost(w, '/coefficients');
    check(JSON.stringify(req.vehicle) === JSON.stringify(paperCase('half car')),
      `the preset sent ${JSON.stringify(req.vehicle)}, the paper's half car is ${JSON.stringify(paperCase('half car'))}`);
    const res = (await api('/coefficients', req)).json;
    check(res.contacts === 2 && res.harmonics.length >= 3, `the API's answer: ${res.contacts} contacts, ${res.harmonics.length} harmonics`);
    const compared = await checkPlots(page, res, 'A');
    // Hover over the coefficient curve at a grid point: the legend reads
    // the API's value (6 significant digits).
    await showTab(page, 'curves');
    const pd = await plotData(page, 'c1-coef-bv');
    const k = 60;
    const box = await page.evaluate(() => {
      const u = window.potholed.plotted['c1-coef-bv'].u;
      u.root.scrollIntoView({ block: 'center' });
      const r = u.over.getBoundingClientRect();
      return { left: r.left, top: r.top };
    });
    const i = at(pd, res.curves.b_over_v, k);
    const px = await page.evaluate(([x]) => window.potholed.plotted['c1-coef-bv'].u.valToPos(x, 'x'), [pd.x[i]]);
    await page.mouse.move(box.left + px, box.top + 40);
    const s = pd.labels.findIndex((l) => l.startsWith('A h3 ')) + 1;
    const shown = await readout(page, 'c1-coef-bv', s);
    const want = res.curves.coefficients_vs_b_over_v[2][0][k];
    check(shown && near(Number(shown), want, 1e-5), `hover at b/v ${pd.x[i]}: the read-out says ${shown}, the API ${want}`);
    // The tables hold the API's modes.
    const modeRows = await page.locator('[data-table="modes-A"] tbody tr').count();
    check(modeRows === res.modes.length, `modes table: ${modeRows} rows, the API has ${res.modes.length} modes`);
    // The modes are named by what moves most: the half car pitches, bounces
    // and hops its axles opposed, then in phase.
    const named = await page.$$eval('[data-table="modes-A"] tbody tr', (rows) => rows.map((r) => [r.children[0].textContent, r.children[1].textContent, r.children[2].textContent]));
    const wantNames = ['body pitch', 'body bounce', 'axle hop, axles 1 and 2, opposed', 'axle hop, axles 1 and 2, in phase'];
    check(JSON.stringify(named.map((r) => r[1])) === JSON.stringify(wantNames), `mode names: ${JSON.stringify(named)}`);
    named.forEach((r, j) => check(r[0] === String(j + 1) && near(Number(r[2]), res.modes[j].frequency_hz, 1e-5), `mode row ${j}: ${r}`));
    await page.mouse.move(0, 0);
    await page.screenshot({ path: join(opt.out, 'dashboard-half-car.png'), fullPage: true });
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${compared} plotted values equal the API's; hover read-out ${shown} N; screenshot ${join(opt.out, 'dashboard-half-car.png')}`;
  },

  // An invalid vehicle: the API's message by the field its pointer names,
  // for a built-in field, an axle of the table and the matrices editor.
  // The tractor with semitrailer: the articulated preset sends the vehicle of
  // examples/tractor-semitrailer.json and plots the API's numbers.
  async tractor_semitrailer(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'tractor-semitrailer');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    const req = lastPost(w, '/coefficients');
    const example = JSON.parse(readFileSync(join(SRC, 'examples/tractor-semitrailer.json'), 'utf8')).vehicle;
    check(JSON.stringify(req.vehicle) === JSON.stringify(example),
      `the preset sent ${JSON.stringify(req.vehicle)}, the example is ${JSON.stringify(example)}`);
    const res = (await api('/coefficients', req)).json;
    check(res.contacts === 5 && res.dofs === 8, `the API's answer: ${res.dofs} DOFs, ${res.contacts} contacts`);
    const compared = await checkPlots(page, res, 'A');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${compared} plotted values of the 5 contacts equal the API's`;
  },

  async invalid_vehicle(browser) {
    const { ctx, page, w } = await open(browser, { expectStatus: [422] });
    await load(page);
    const scope = '#vehicle-A';
    const cases = [
      { setup: async () => page.locator(scope).getByLabel(/^Sprung mass/).fill('-36000'), pointer: '/vehicle/sprung_mass', label: 'Sprung mass' },
      {
        setup: async () => {
          const before = await generation(page);
          await page.selectOption('[data-test="preset-A"]', 'half-car');
          await settled(page, before);
          await page.locator(scope).getByLabel('Axle 2: Tyre stiffness').fill('stiff');
        },
        pointer: '/vehicle/axles/1/tire_stiffness', label: 'Axle 2: Tyre stiffness',
      },
      {
        setup: async () => {
          await page.locator(scope).getByLabel(/^Model/).selectOption('matrices');
          const ed = page.locator(scope).getByLabel('Vehicle as JSON');
          const text = (await ed.inputValue()).replace(/\[0,\s*4000\]/, '[5, 4000]');
          check(text.includes('[5, 4000]'), `the editor holds no [0, 4000] row: ${text}`);
          await ed.fill(text);
        },
        pointer: '/vehicle/mass', label: 'Vehicle as JSON', prefixed: true,
      },
    ];
    const seen = [];
    for (const c of cases) {
      await c.setup();
      const g = await generation(page);
      await page.click('#compute');
      check(await settled(page, g) === 'error', `${c.pointer}: the page did not report the refusal`);
      const req = lastPost(w, '/coefficients');
      const pb = (await api('/coefficients', req)).json;
      const item = pb.errors.find((e) => e.pointer === c.pointer);
      check(item, `the API's problem names no ${c.pointer}: ${JSON.stringify(pb)}`);
      const { text, invalid } = await fieldError(page, scope, c.label);
      const want = c.prefixed ? `${item.pointer}: ${item.message}` : item.message;
      check(text.includes(want), `by "${c.label}": "${text}", the API says "${want}"`);
      // Once, though /coefficients and /simulate both refused it.
      check(text.split(want).length === 2, `by "${c.label}" the message shows more than once: "${text}"`);
      check(invalid === 'true', `"${c.label}" is not marked aria-invalid`);
      const alert = await page.textContent('#problem');
      check(alert.includes(pb.title), `the alert says "${alert}", the problem's title is ${pb.title}`);
      // The keyboard user lands on the field at fault.
      const focused = await page.evaluate(() => document.activeElement?.getAttribute('aria-invalid'));
      check(focused === 'true', 'focus did not move to the field at fault');
      seen.push(`${c.pointer}: "${item.message}"`);
    }
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return seen.join('; ');
  },

  // Steel against air suspension: both vehicles in the same plots.
  async overlay(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.click('#compare-steel-air');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    const reqs = w.posts.filter((p) => p.path === '/coefficients').slice(-2).map((p) => p.body);
    const byKs = Object.fromEntries(reqs.map((r) => [r.vehicle.suspension_stiffness, r]));
    check(JSON.stringify(byKs[8e6]?.vehicle) === JSON.stringify(paperCase('quarter car, steel')), `vehicle A sent: ${JSON.stringify(byKs[8e6]?.vehicle)}`);
    check(JSON.stringify(byKs[4e6]?.vehicle) === JSON.stringify(paperCase('quarter car, air')), `vehicle B sent: ${JSON.stringify(byKs[4e6]?.vehicle)}`);
    const resA = (await api('/coefficients', byKs[8e6])).json;
    const resB = (await api('/coefficients', byKs[4e6])).json;
    const n = (await checkPlots(page, resA, 'A')) + (await checkPlots(page, resB, 'B'));
    const pd = await plotData(page, 'c1-coef-bv');
    const dashed = pd.labels.filter((l, i) => l.startsWith('B ') && pd.dash[i]).length;
    check(dashed === resB.harmonics.length, `B's ${resB.harmonics.length} curves should be dashed: ${dashed} are`);
    const tables = await page.locator('[data-table^="harmonics-"]').count();
    check(tables === 2, `${tables} harmonics tables, want 2`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${n} plotted values of both vehicles equal the API's; series: ${pd.labels.join(', ')}`;
  },

  // Keyboard only: the arrow keys move along the result tabs, Tab goes
  // into the panel and reaches its charts, the arrow keys move a chart's
  // read-out, Space switches its axis.
  async keyboard(browser) {
    const { ctx, page, w } = await open(browser);
    const { st } = await load(page);
    check(st === 'done', 'not computed');
    const res = (await api('/coefficients', lastPost(w, '/coefficients'))).json;
    await page.focus('[data-tab="overview"]');
    for (let i = 0; i < 3; i++) await page.keyboard.press('ArrowRight');
    const tab = await page.evaluate(() => document.activeElement?.dataset.tab);
    const shown = await page.evaluate(() => !document.querySelector('[data-panel="curves"]').hidden);
    check(tab === 'curves' && shown, `three ArrowRights from Overview reach ${tab} (its panel shown: ${shown})`);
    const chartAfterTabs = async (want) => {
      for (let i = 0; i < 40; i++) {
        await page.keyboard.press('Tab');
        const at = await page.evaluate(() => (document.activeElement?.matches('.chart') ? document.activeElement.closest('figure.plot').dataset.plot : null));
        if (at) return at;
      }
      return null;
    };
    const first = await chartAfterTabs();
    check(first === 'phi', `Tab reached ${first}, want the first chart, phi`);
    const name = await chartAfterTabs();
    check(name === 'c1-coef-bv', `more Tabs reach ${name}, want c1-coef-bv`);
    await page.keyboard.press('End');
    const x = res.curves.b_over_v.at(-1) * res.speed;
    const shownX = await readout(page, name, 0);
    check(near(Number(shownX), x, 1e-5), `End: the read-out says b ${shownX} m, the last grid point is ${x} m`);
    await page.keyboard.press('m');
    const shownC = await readout(page, name, 2);
    const want = res.harmonics[1].coefficients[0];
    check(near(Number(shownC), want, 1e-5), `M: the read-out says ${shownC}, the API's h2 coefficient is ${want}`);
    // The log switch is a keyboard control too: back to it with Shift+Tab.
    for (let i = 0; i < 8; i++) {
      await page.keyboard.press('Shift+Tab');
      if (await page.evaluate(() => document.activeElement?.labels?.[0]?.textContent === 'log y')) break;
    }
    await page.keyboard.press('Space');
    const logY = await page.evaluate(() => window.potholed.plotted['c1-coef-bv'].u.scales.y.distr);
    check(logY === 3, `Space on "log y" left distr ${logY}`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `ArrowRight to the Curves tab; Tab to ${first} and ${name}; End and M read ${shownX} m and ${shownC} N; log y by Space`;
  },

  // The road: a profile pasted as two columns, then a second irregularity.
  async road(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const road = page.locator('#road');
    await road.getByLabel('Shape').first().selectOption('profile');
    await road.getByLabel('Profile').fill('x;elevation\n0, 0\n0.3\t-0.006\n0.6 -0.012\n\n0.9;-0.006\n1.2 0\n');
    let g = await generation(page);
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    let req = lastPost(w, '/coefficients');
    check(JSON.stringify(req.irregularity) === JSON.stringify({ shape: 'profile', x: [0, 0.3, 0.6, 0.9, 1.2], elevation: [0, -0.006, -0.012, -0.006, 0], offset: 0 }),
      `the profile sent: ${JSON.stringify(req.irregularity)}`);
    await checkPlots(page, (await api('/coefficients', req)).json, 'A');
    await page.click('#add-irregularity');
    g = await generation(page);
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    req = lastPost(w, '/coefficients');
    check(Array.isArray(req.irregularity) && req.irregularity.length === 2 && req.irregularity[1].shape === 'half_sine',
      `two irregularities sent as ${JSON.stringify(req.irregularity)}`);
    check(!req.curves.b_over_v, 'b/v curves asked for a sequence');
    const res = (await api('/coefficients', req)).json;
    const pd = await plotData(page, 'c1-coef-speed');
    const h = 0;
    const k = 50;
    check(pd.ys[h][at(pd, res.curves.speed, k)] === res.curves.coefficients_vs_speed[h][0][k], 'the sequence\'s speed curve differs from the API\'s');
    check(!(await plotData(page, 'phi')), 'a Phi plot was drawn for a sequence');
    check(!(await plotData(page, 'c1-coef-bv')) && !(await plotData(page, 'c1-alpha')), 'a curve against the width or alpha was drawn for a sequence');
    const note = await page.textContent('#panel-curves .note');
    check(/single irregularity/.test(note), `the Curves tab does not say why the width curves are missing: "${note}"`);
    check(await page.locator('#panel-curves figure.empty').count() === 0, 'an empty placeholder figure');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return 'profile parsed from mixed separators with a header; a sequence draws the speed curves only';
  },

  // The CSV button: the API's CSV, as downloaded.
  async csv(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-vehicle="A"] button:text("All curves (CSV)")')]);
    const text = readFileSync(await dl.path(), 'utf8');
    const post = w.posts.filter((p) => p.path === '/coefficients').at(-1);
    check(/text\/csv/.test(post.accept ?? ''), `the download asked for ${post.accept}`);
    const lines = text.split('\r\n').filter((l) => l !== '');
    const res = (await api('/coefficients', post.body)).json;
    const want = 1 + 1 + res.curves.b_over_v.length + res.curves.speed.length;
    check(lines.length === want, `${lines.length} lines, want ${want}`);
    check(lines[0].startsWith('sweep,b_over_v [s],speed [m/s],phi h1 [1]'), `header ${lines[0]}`);
    const apiCsv = (await api('/coefficients', post.body, 'text/csv')).text;
    check(text === apiCsv, 'the download differs from the API\'s CSV');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${lines.length} lines downloaded`;
  },

  // The page against a stand-in for the API (route mocking in the
  // browser): the damping fields appear and are sent when the contract
  // names them, and a /simulate answer is drawn.
  // The real API's side is checked by damping_api and history_api.
  async stand_in_api(browser) {
    const { ctx, page, w } = await open(browser, { expectStatus: [422] });
    const spec = await (await fetch(`${target.origin}/openapi.yaml`)).text();
    await page.route('**/openapi.yaml', (r) => r.fulfill({ status: 200, contentType: 'application/yaml', body: `${spec}\n# stand-in\n  /simulate:\n# suspension_damping\n` }));
    const n = 400;
    const sim = { time: [], contact_forces: [[]], peak_force: [0], peak_time: [0] };
    for (let i = 0; i < n; i++) {
      sim.time.push(i / 200);
      sim.contact_forces[0].push(1e5 * Math.sin(i / 10) * Math.exp(-i / 150));
    }
    sim.peak_force[0] = Math.max(...sim.contact_forces[0].map(Math.abs));
    sim.peak_time[0] = sim.time[sim.contact_forces[0].map(Math.abs).indexOf(sim.peak_force[0])];
    await page.route('**/simulate', (r) => r.fulfill({ status: 200, contentType: 'application/json', body: JSON.stringify(sim) }));
    await load(page);
    const simReq = lastPost(w, '/simulate');
    check(simReq && simReq.duration === 2 && simReq.sample_rate === 1000 && simReq.vehicle && simReq.irregularity && simReq.speed === 20,
      `the /simulate request: ${JSON.stringify(simReq)}`);
    const pd = await plotData(page, 'c1-loads');
    check(pd && pd.drawn, 'no time-history plot');
    const dyn = pd.labels.indexOf('A dynamic');
    check(dyn >= 0, `no dynamic series: ${pd.labels.join('; ')}`);
    for (const k of [0, 123, n - 1]) check(pd.ys[dyn][k] === sim.contact_forces[0][k] && pd.x[k] === sim.time[k], `history point ${k} differs`);
    const peak = await page.textContent('[data-table="peaks"] tbody');
    check(peak.includes(String(Number(sim.peak_force[0].toPrecision(6)))), `peaks table: ${peak}`);
    const sd = page.locator('#vehicle-A').getByLabel('Suspension damping');
    check(await sd.isVisible(), 'no suspension damping field');
    await sd.fill('2500');
    const g = await generation(page);
    await page.click('#compute');
    await settled(page, g);
    const req = lastPost(w, '/coefficients');
    check(req.vehicle.suspension_damping === 2500, `the damping sent: ${JSON.stringify(req.vehicle)}`);
    // Today's API refuses the member: its message shows by the field.
    const real = await api('/coefficients', req);
    if (real.status === 422) {
      const item = real.json.errors.find((e) => e.pointer === '/vehicle/suspension_damping');
      const { text } = await fieldError(page, '#vehicle-A', 'Suspension damping');
      check(item && text.includes(item.message), `by the damping field: "${text}", the API: ${JSON.stringify(real.json.errors)}`);
    }
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `stand-in /simulate drawn (${n} samples); suspension_damping sent (the daemon answered ${real.status})`;
  },

  // A daemon with a token: the page loads without it, asks for it when the
  // API answers 401, and then sends it with every call.
  async token(browser) {
    check(opt.authBase && opt.token, 'the case needs --auth-base and --token');
    const saved = target.origin;
    target.origin = new URL(opt.authBase).origin;
    try {
      const { ctx, page, w } = await open(browser, { expectStatus: [401] });
      const sent = [];
      page.on('request', (r) => {
        if (new URL(r.url()).pathname !== '/') sent.push([new URL(r.url()).pathname, r.headers().authorization]);
      });
      await page.goto(`${opt.authBase}/`);
      await page.waitForSelector('#auth:not([hidden])', { timeout: 20000 });
      const asked = sent.find(([p]) => p === '/openapi.yaml');
      check(asked && asked[1] === undefined, `the first /openapi.yaml was sent with ${asked?.[1]}`);
      await page.getByLabel(/^Bearer token/).fill(opt.token);
      await page.getByRole('button', { name: 'Use this token' }).click();
      check(await settled(page, 0) === 'done', await page.textContent('#status'));
      const post = sent.filter(([p]) => p === '/coefficients');
      check(post.length > 0 && post.every(([, a]) => a === `Bearer ${opt.token}`), `POST /coefficients sent ${JSON.stringify(post)}`);
      const assets = sent.filter(([p]) => p.startsWith('/assets/'));
      check(assets.every(([, a]) => a === undefined), 'a file of the page was asked for with the token');
      check(w.errors.length === 0, w.errors.join('; '));
      await ctx.close();
      return `token asked for after a 401, then sent with ${post.length} POST /coefficients`;
    } finally {
      target.origin = saved;
    }
  },

  // The loads in time against the real POST /simulate, and its CSV.
  async history_api(browser) {
    const { ctx, page, w } = await open(browser);
    const { st } = await load(page);
    check(st === 'done', await page.textContent('#status'));
    const req = lastPost(w, '/simulate');
    check(req, 'the page sent no /simulate request: does openapi.yaml document /simulate?');
    const sim = (await api('/simulate', req)).json;
    const pd = await plotData(page, 'c1-loads');
    check(pd && pd.drawn, 'no time-history plot');
    const dyn = pd.labels.indexOf('A dynamic');
    for (const k of [0, Math.floor(sim.time.length / 2), sim.time.length - 1]) {
      check(pd.x[k] === sim.time[k] && pd.ys[dyn][k] === sim.contact_forces[0][k], `time-history sample ${k}: plotted ${pd.ys[dyn][k]}, the API ${sim.contact_forces[0][k]}`);
    }
    // The server's CSV of the history, downloaded.
    await showTab(page, 'loads');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#panel-loads button:text("vehicle A")')]);
    const text = readFileSync(await dl.path(), 'utf8');
    check(text === (await api('/simulate', req, 'text/csv')).text, 'the history CSV differs from the API\'s');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${sim.time.length} samples, peak ${sim.peak_force[0]} N`;
  },

  // Total tyre loads: the quarter car over a 2 cm deep, 0.1 m wide cosine
  // at 20 m/s leaves the road during the passage (its static load is
  // 392 kN, the total falls below 0 for a few milliseconds).  The total
  // plot is static + dynamic, sample by sample, the stretches below zero
  // are shaded, and the table shows the least total load.
  async total_loads(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const road = page.locator('#road');
    await road.getByLabel(/^Depth a/).first().fill('0.02');
    await road.getByLabel(/^Width b/).first().fill('0.1');
    await page.locator('#history-fields').getByLabel(/^Sample rate/).fill('20000');
    await page.locator('#history-fields').getByLabel(/^Duration/).fill('0.5');
    const g = await generation(page);
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    const req = lastPost(w, '/simulate');
    check(req && req.sample_rate === 20000 && req.irregularity.width === 0.1, `the /simulate request: ${JSON.stringify(req)}`);
    const sim = (await api('/simulate', req)).json;
    const res = (await api('/coefficients', lastPost(w, '/coefficients'))).json;
    const st = sim.static_contact_forces?.[0] ?? res.static_contact_forces[0];
    const total = sim.contact_forces[0].map((f) => st + f);
    const least = Math.min(...total);
    check(least < 0, `the scenario should lift the tyre off: least total ${least} N`);
    const pd = await plotData(page, 'c1-loads');
    check(pd && pd.drawn, 'no load plot');
    check(JSON.stringify(pd.labels) === JSON.stringify(['A total', 'A static', 'A dynamic', 'A static + peak bound', 'A static - peak bound']), `series: ${pd.labels.join('; ')}`);
    // The band: static +- peak_bound, from t_free on (the bound holds
    // after the passage), nothing before.
    const pb = res.peak_bound[0];
    sim.time.forEach((t, k) => {
      const hi = pd.ys[3][k];
      const lo = pd.ys[4][k];
      if (t >= res.reference_time) check(hi === st + pb && lo === st - pb, `band at t = ${t}: ${lo} .. ${hi}, want ${st} -+ ${pb}`);
      else check(hi === null && lo === null, `band drawn before t_free at t = ${t}`);
    });
    const kmin = total.indexOf(least);
    for (const k of [0, kmin, Math.floor(total.length / 2), total.length - 1]) {
      check(pd.x[k] === sim.time[k] && pd.ys[0][k] === total[k], `total sample ${k}: plotted ${pd.ys[0][k]}, static + dynamic ${total[k]}`);
      check(pd.ys[1][k] === st, `static line at ${k}: ${pd.ys[1][k]}`);
      check(pd.ys[2][k] === sim.contact_forces[0][k], `dynamic sample ${k}: plotted ${pd.ys[2][k]}, the API ${sim.contact_forces[0][k]}`);
    }
    const shaded = await page.evaluate(() => window.potholed.plotted['c1-loads'].shaded);
    check(shaded.length > 0, 'nothing shaded');
    total.forEach((v, k) => {
      if (v < 0) check(shaded.some(([a, b]) => a <= sim.time[k] && sim.time[k] <= b), `t = ${sim.time[k]} s (total ${v} N) is not shaded`);
    });
    check(shaded.every(([a, b]) => total.some((v, k) => v < 0 && sim.time[k] >= a && sim.time[k] <= b)), `a shaded stretch with no negative total: ${JSON.stringify(shaded)}`);
    const peaks = await page.textContent('[data-table="peaks"] tbody');
    check(peaks.includes(String(Number(least.toPrecision(6)))), `peaks table lacks the least total ${least}: ${peaks}`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `least total ${least} N at ${sim.time[kmin]} s; ${shaded.length} shaded stretch(es)`;
  },

  // A damped quarter car, computed and shown.
  async damping_api(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await page.locator('#vehicle-A').getByLabel('Suspension damping').fill('20000');
    await page.locator('#vehicle-A').getByLabel('Tyre damping').fill('2000');
    const g = await generation(page);
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    const req = lastPost(w, '/coefficients');
    check(req.vehicle.suspension_damping === 20000 && req.vehicle.tire_damping === 2000, JSON.stringify(req.vehicle));
    const res = (await api('/coefficients', req)).json;
    const cells = await page.locator('[data-table="harmonics-A"] thead').textContent();
    check(/Decay rate/.test(cells), `the harmonics table has no decay rate: ${cells}`);
    const pd = await plotData(page, 'c1-coef-bv');
    check(pd.ys[0][at(pd, res.curves.b_over_v, 10)] === res.curves.coefficients_vs_b_over_v[0][0][10], 'damped coefficient curve differs');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return 'damped quarter car drawn';
  },
};
