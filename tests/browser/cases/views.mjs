// The result panels of the scenario: a fleet of five, the speed unit, the
// width axis, the spectrum with a bridge's frequencies, the scenario in
// the URL, and the layout at 1,280 and 400 px with a screenshot of each
// panel.

import { join } from 'node:path';
import {
  opt, check, near, api, open, settled, generation, load, plotData, checkPlots, showTab, overflow, choosePreset,
} from '../lib.mjs';

const TABS = ['overview', 'loads', 'spectrum', 'curves'];

// The /coefficients bodies of the last computation (one a vehicle).
async function lastBodies(page) {
  return page.evaluate(() => window.potholed.state.requests);
}

async function clickAndSettle(page, selector) {
  const g = await generation(page);
  await page.click(selector);
  return settled(page, g);
}

// The spectrum plot of contact p against the API's answers res (by name).
async function checkSpectrum(page, p, answers) {
  const pd = await plotData(page, `c${p + 1}-spectrum`);
  check(pd && pd.drawn, `no spectrum plot for contact ${p + 1}`);
  let n = 0;
  for (const [name, res] of Object.entries(answers)) {
    if (p >= res.contacts) continue;
    const s = pd.labels.indexOf(`vehicle ${name}`);
    check(s >= 0, `spectrum c${p + 1}: no series for ${name} (${pd.labels.join('; ')})`);
    const want = new Map(res.harmonics.map((hm) => [hm.frequency_hz, Math.abs(hm.coefficients[p])]));
    pd.x.forEach((f, i) => {
      const v = pd.ys[s][i];
      if (want.has(f)) check(v === want.get(f), `spectrum c${p + 1} ${name} at ${f} Hz: ${v}, the API's |C| ${want.get(f)}`);
      else check(v === null, `spectrum c${p + 1} ${name}: a stem at ${f} Hz, which is no harmonic of it`);
      if (want.has(f)) n++;
    });
    check([...want.keys()].every((f) => pd.x.includes(f)), `spectrum c${p + 1} ${name}: a harmonic is missing`);
  }
  check(pd.xLabel === 'frequency (Hz)' && pd.yLabel === '|C| (N)', `spectrum axes: ${pd.xLabel}, ${pd.yLabel}`);
  return n;
}

export const CASES = {
  // Five vehicles, up to the tractor with semitrailer, on the same plots:
  // each vehicle's curves, loads and stems are the API's.
  async fleet_five(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    for (let i = 0; i < 4; i++) check(await clickAndSettle(page, '#add-vehicle') === 'done', await page.textContent('#status'));
    check(await page.locator('#add-vehicle').isHidden(), 'the fleet has five vehicles and still offers to add one');
    const bodies = await lastBodies(page);
    check(Object.keys(bodies).join('') === 'ABCDE', `vehicles computed: ${Object.keys(bodies)}`);
    check(bodies.E.vehicle.model === 'articulated' && bodies.E.vehicle.axles.length === 5, `vehicle E: ${JSON.stringify(bodies.E.vehicle).slice(0, 80)}`);
    const answers = {};
    for (const [name, body] of Object.entries(bodies)) answers[name] = (await api('/coefficients', body)).json;
    let compared = 0;
    for (const [name, res] of Object.entries(answers)) compared += await checkPlots(page, res, name);
    let stems = 0;
    for (let p = 0; p < 5; p++) stems += await checkSpectrum(page, p, answers);
    // The loads: every vehicle on contact 1, only the tractor on contact 5.
    const l1 = await plotData(page, 'c1-loads');
    const l5 = await plotData(page, 'c5-loads');
    check(['A', 'B', 'C', 'D', 'E'].every((n) => l1.labels.includes(`${n} total`)), `contact 1 loads: ${l1.labels.join('; ')}`);
    check(l5.labels.filter((l) => l.endsWith(' total')).join() === 'E total', `contact 5 loads: ${l5.labels.join('; ')}`);
    const tables = await page.locator('[data-table^="modes-"]').count();
    check(tables === 5, `${tables} modes tables, want 5`);
    // Modes named by what moves most: the quarter car bounces, then hops
    // its axle; no mode of the tractor with semitrailer is left unnamed.
    const names = async (v) => page.$$eval(`[data-table="modes-${v}"] tbody tr`, (rows) => rows.map((r) => r.children[1].textContent));
    const qa = await names('A');
    check(JSON.stringify(qa) === JSON.stringify(['body bounce', 'axle hop']), `quarter car modes: ${qa}`);
    const te = await names('E');
    check(te.length === answers.E.modes.length && te.every((n) => !/^mode \d/.test(n)) && te.some((n) => n.startsWith('trailer')) && te.some((n) => n.startsWith('axle hop, axle')),
      `tractor with semitrailer modes: ${te.join('; ')}`);
    for (const tab of TABS) {
      await showTab(page, tab);
      const o = await overflow(page);
      check(o.length === 0, `${tab} at 1300 px: ${o.join('; ')}`);
      await page.screenshot({ path: join(opt.out, `dashboard-fleet-${tab}.png`), fullPage: true });
    }
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${compared} curve values and ${stems} stems of five vehicles equal the API's; screenshots dashboard-fleet-*.png`;
  },

  // The overview's tables hold the API's numbers, cell by cell (6
  // significant digits, as the page writes them): the loads per contact,
  // the modes, the harmonics and the coefficients of the half car.
  async overview_tables(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    check(await choosePreset(page, 'half-car') === 'done', await page.textContent('#status'));
    const res = (await api('/coefficients', (await lastBodies(page)).A)).json;
    const cells = (name) => page.$$eval(`[data-table="${name}"] tbody tr`, (rows) => rows.map((r) => [...r.children].map((c) => c.textContent)));
    const same = (shown, want, what) => check(near(Number(shown), want, 5e-6) || (want === 0 && Number(shown) === 0), `${what}: the page says ${shown}, the API ${want}`);
    let n = 0;
    const contacts = await cells('contacts-A');
    check(contacts.length === res.contacts, `${contacts.length} contact rows, the API has ${res.contacts}`);
    contacts.forEach((r, p) => {
      check(r[0] === `Contact ${p + 1}`, `contact row ${p}: ${r[0]}`);
      same(r[1], res.contact_positions[p], `position of contact ${p + 1}`);
      same(r[2], res.static_contact_forces[p], `static load of contact ${p + 1}`);
      same(r[3], res.peak_bound[p], `peak bound of contact ${p + 1}`);
      same(r[4], res.rms[p], `rms of contact ${p + 1}`);
      same(r[5], res.static_contact_forces[p] - res.peak_bound[p], `static less peak bound, contact ${p + 1}`);
      n += 5;
    });
    const modes = await cells('modes-A');
    modes.forEach((r, j) => {
      const m = res.modes[j];
      same(r[2], m.frequency_hz, `mode ${j + 1} frequency`);
      same(r[3], m.modal_mass, `mode ${j + 1} modal mass`);
      same(r[4], m.modal_stiffness, `mode ${j + 1} modal stiffness`);
      r[5].split(', ').forEach((v, p) => same(v, m.scaling[p], `mode ${j + 1} scaling ${p + 1}`));
      r[6].split(', ').forEach((v, i) => same(v, m.shape[i], `mode ${j + 1} shape ${i + 1}`));
      n += 3 + m.scaling.length + m.shape.length;
    });
    const harm = await cells('harmonics-A');
    check(harm.length === res.harmonics.length, `${harm.length} harmonic rows, the API has ${res.harmonics.length}`);
    harm.forEach((r, k) => {
      const x = res.harmonics[k];
      check(r[0] === String(k + 1), `harmonic row ${k}: ${r[0]}`);
      same(r[1], x.frequency_hz, `harmonic ${k + 1} frequency`);
      check(r[2] === x.modes.map((j) => `${j + 1} (${modes[j][1]})`).join(', '), `harmonic ${k + 1} modes: ${r[2]}`);
      same(r[3], x.gamma, `harmonic ${k + 1} gamma`);
      same(r[4], x.phi, `harmonic ${k + 1} Phi`);
      n += 4;
    });
    const coef = await cells('coefficients-A');
    check(coef.length === res.harmonics.length * res.contacts, `${coef.length} coefficient rows`);
    coef.forEach((r) => {
      const x = res.harmonics[Number(r[0]) - 1];
      const p = Number(r[1]) - 1;
      same(r[2], x.alpha[p], `alpha h${r[0]} c${r[1]}`);
      same(r[3], x.coefficients[p], `C h${r[0]} c${r[1]}`);
      same(r[4], x.phase[p], `phase h${r[0]} c${r[1]}`);
      same(r[5], x.envelope[p], `envelope h${r[0]} c${r[1]}`);
      n += 4;
    });
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${n} cells of the overview's four tables equal the API's`;
  },

  // km/h: every speed field and speed axis follows, the API still gets m/s.
  async units_kmh(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await page.getByLabel('km/h', { exact: true }).check();
    const speed = page.getByLabel(/^Speed v/);
    check(await speed.inputValue() === '72', `20 m/s shows as ${await speed.inputValue()} km/h`);
    const label = await page.evaluate(() => document.querySelector(`label[for="${[...document.querySelectorAll('#passage input')][0].id}"]`).textContent);
    check(label === 'Speed v (km/h)', `the speed field is labelled "${label}"`);
    const from = page.getByLabel(/^Speed curves: from/);
    check(await from.inputValue() === '7.2', `the speed curves start at ${await from.inputValue()} km/h, want 7.2`);
    let res = (await api('/coefficients', (await lastBodies(page)).A)).json;
    await checkPlots(page, res, 'A', { speedFactor: 3.6 });
    const alpha = await plotData(page, 'c1-alpha');
    check(alpha.xLabel === 'v (km/h)', `the speed axis says ${alpha.xLabel}`);
    // Typed in km/h, sent in m/s.
    await speed.fill('90');
    check(await clickAndSettle(page, '#compute') === 'done', await page.textContent('#status'));
    const body = (await lastBodies(page)).A;
    check(body.speed === 25 && body.curves.speed.min === 2 && body.curves.speed.max === 40, `sent speed ${body.speed}, curves ${JSON.stringify(body.curves.speed)}`);
    res = (await api('/coefficients', body)).json;
    const n = await checkPlots(page, res, 'A', { speedFactor: 3.6 });
    // Back to m/s: the typed 90 km/h is 25 m/s, exactly.
    await page.getByLabel('m/s', { exact: true }).check();
    check(await speed.inputValue() === '25', `90 km/h shows as ${await speed.inputValue()} m/s`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `72 km/h shown for 20 m/s, 90 km/h sent as 25 m/s; ${n} values on km/h axes equal the API's`;
  },

  // The width axis: b in m at the scenario's speed by default, b/v in s on
  // request; Phi_j drawn once.
  async width_axis(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    check(await choosePreset(page, 'half-car') === 'done', await page.textContent('#status'));
    const res = (await api('/coefficients', (await lastBodies(page)).A)).json;
    await checkPlots(page, res, 'A', { width: 'b' });
    const bvPlot = await plotData(page, 'c1-coef-bv');
    check(bvPlot.xLabel === 'b (m)', `width axis: ${bvPlot.xLabel}`);
    await showTab(page, 'curves');
    await page.getByLabel('b/v (s)', { exact: true }).check();
    await page.waitForFunction(() => window.potholed.plotted['c1-coef-bv']?.spec.xLabel === 'b/v (s)');
    const n = await checkPlots(page, res, 'A', { width: 'bv' });
    const phis = await page.evaluate(() => Object.keys(window.potholed.plotted).filter((k) => k.includes('phi')));
    check(phis.join() === 'phi', `Phi plots: ${phis}`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${n} values on the b/v axis equal the API's, after the width axis in m; one Phi plot`;
  },

  // The spectrum: stems at the API's harmonics; a bridge's frequencies
  // marked, the API's, when the Bridge tab has computed one.
  async spectrum(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const body = (await lastBodies(page)).A;
    const res = (await api('/coefficients', body)).json;
    const stems = await checkSpectrum(page, 0, { A: res });
    let pd = await plotData(page, 'c1-spectrum');
    check(pd.vlines.length === 0, 'bridge frequencies marked with no bridge');
    const { curves, ...rest } = body;
    const br = await api('/bridges', { ...rest, bridge: { span: 10, frequency_hz: 4, mass_per_length: 1e4, damping_ratio: 0.02, modes: 3, start: 2 } });
    check(br.status === 200, `POST /bridges: ${br.status} ${br.text.slice(0, 200)}`);
    // As the Bridge tab does when it has an answer.
    await page.evaluate((b) => {
      window.potholed.ctx.bridge = b;
      window.potholed.ctx.emit('bridge');
    }, br.json);
    await page.waitForFunction(() => window.potholed.plotted['c1-spectrum']?.spec.vlines.length > 0);
    pd = await plotData(page, 'c1-spectrum');
    const f = br.json.bridge.frequencies_hz;
    const fmax = Math.max(...res.harmonics.map((x) => x.frequency_hz));
    const want = f.filter((x, n) => n === 0 || x <= 1.25 * fmax);
    check(JSON.stringify(pd.vlines.map((v) => v.x)) === JSON.stringify(want), `marks at ${pd.vlines.map((v) => v.x)}, the bridge's ${f} (in range: ${want})`);
    check(pd.vlines.every((v, n) => v.label === `bridge ${n + 1}`), `mark labels ${pd.vlines.map((v) => v.label)}`);
    check(want.every((x) => pd.x.includes(x)), 'the axis does not reach the marked frequencies');
    await checkSpectrum(page, 0, { A: res });
    await showTab(page, 'spectrum');
    await page.screenshot({ path: join(opt.out, 'dashboard-spectrum.png'), fullPage: true });
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${stems} stems equal the API's |C|; bridge marks at ${want.join(', ')} Hz`;
  },

  // The scenario in the URL: a link opened elsewhere, and a reload, send
  // the same requests and show the same tab and unit.
  async share(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    check(await clickAndSettle(page, '#compare-steel-air') === 'done', await page.textContent('#status'));
    await page.getByLabel('km/h', { exact: true }).check();
    await page.getByLabel(/^Speed v/).fill('90');
    const road = page.locator('#road');
    await road.getByLabel(/^Width b/).first().fill('0.8');
    check(await clickAndSettle(page, '#compute') === 'done', await page.textContent('#status'));
    await showTab(page, 'spectrum');
    const before = await lastBodies(page);
    const url = page.url();
    check(/#s=/.test(url), `no scenario in the URL: ${url}`);
    const second = await open(browser);
    await second.page.goto(url);
    check(await settled(second.page, 0) === 'done', await second.page.textContent('#status'));
    const after = await lastBodies(second.page);
    check(JSON.stringify(after) === JSON.stringify(before), `the link sent ${JSON.stringify(after).slice(0, 300)}, the page had ${JSON.stringify(before).slice(0, 300)}`);
    check(await second.page.getByLabel('km/h', { exact: true }).isChecked(), 'the link lost the unit');
    check(await second.page.getByLabel(/^Speed v/).inputValue() === '90', 'the link lost the speed as shown');
    const tab = await second.page.getAttribute('[data-tab="spectrum"]', 'aria-selected');
    check(tab === 'true', 'the link did not open the spectrum tab');
    // A reload keeps it too.
    await second.page.reload();
    check(await settled(second.page, 0) === 'done', await second.page.textContent('#status'));
    check(JSON.stringify(await lastBodies(second.page)) === JSON.stringify(before), 'a reload changed the scenario');
    check(second.w.errors.length === 0, second.w.errors.join('; '));
    await second.ctx.close();
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${url.length} characters of URL reproduce two vehicles at 90 km/h over a 0.8 m pothole, in the spectrum tab`;
  },

  // Every panel at 1,280 and at 400 px: no horizontal overflow, results
  // first on a laptop; a screenshot of each.
  async layout(browser) {
    const { ctx, page, w } = await open(browser);
    await page.setViewportSize({ width: 1280, height: 900 });
    await load(page);
    check(await clickAndSettle(page, '#compare-steel-air') === 'done', await page.textContent('#status'));
    check(await clickAndSettle(page, '#add-vehicle') === 'done', await page.textContent('#status'));
    // Results beside the scenario, on the first screen.
    const box = await page.evaluate(() => {
      const r = document.querySelector('[role="tablist"]').getBoundingClientRect();
      const s = document.getElementById('scenario').getBoundingClientRect();
      return { tabsTop: r.top, tabsLeft: r.left, scenarioRight: s.right };
    });
    check(box.tabsTop < 200 && box.tabsLeft >= box.scenarioRight - 1, `the results start at ${JSON.stringify(box)}`);
    const shots = [];
    for (const width of [1280, 400]) {
      await page.setViewportSize({ width, height: 900 });
      for (const tab of TABS) {
        await showTab(page, tab);
        await page.waitForTimeout(100);
        const o = await overflow(page);
        check(o.length === 0, `${tab} at ${width} px: ${o.join('; ')}`);
        const path = join(opt.out, `dashboard-${tab}-${width}.png`);
        await page.screenshot({ path, fullPage: true });
        shots.push(path);
      }
    }
    // At 400 px the page starts with its results, the scenario folded.
    const narrow = await open(browser);
    await narrow.page.setViewportSize({ width: 400, height: 800 });
    await load(narrow.page);
    check(await narrow.page.locator('#request').isHidden(), 'at 400 px the scenario is not folded');
    await narrow.page.click('#toggle-scenario');
    check(await narrow.page.locator('#request').isVisible(), '"Show" does not unfold the scenario');
    const o = await overflow(narrow.page);
    check(o.length === 0, `the scenario at 400 px: ${o.join('; ')}`);
    await narrow.page.screenshot({ path: join(opt.out, 'dashboard-scenario-400.png'), fullPage: true });
    check(narrow.w.errors.length === 0, narrow.w.errors.join('; '));
    await narrow.ctx.close();
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `no overflow in ${TABS.length} panels at 1280 and 400 px; ${shots.length + 1} screenshots in ${opt.out}`;
  },
};
