// The bridge panel: the example of examples/bridge-half-car.json against
// the API's own answer for the request the page sent, its CSV downloads,
// the speed unit and the link, a refusal by its field, and the layout.

import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { SRC, opt, check, near, api, open, load, settled, generation, plotData, at, fieldError, lastPost, unlabelled } from '../lib.mjs';

const EXAMPLE = JSON.parse(readFileSync(join(SRC, 'examples/bridge-half-car.json'), 'utf8'));
const PANEL = '#panel-bridge';

const bridgeGen = (page) => page.evaluate(() => Number(document.getElementById('panel-bridge').dataset.generation ?? 0));

// Waits for the bridge panel to finish a computation past generation after.
async function bridgeSettled(page, after) {
  await page.waitForFunction((g) => {
    const r = document.getElementById('panel-bridge');
    return ['done', 'error', 'note'].includes(r.dataset.state) && Number(r.dataset.generation ?? 0) > g;
  }, after, { timeout: 60000 });
  return page.evaluate(() => document.getElementById('panel-bridge').dataset.state);
}

// Loads the page, opens the bridge tab and runs its example; returns the
// request the page sent and the API's answer to it, fetched from here.
async function runExample(page, w) {
  await load(page);
  await page.click('[data-tab="bridge"]');
  const g = await bridgeGen(page);
  await page.click('[data-role="bridge-example"]');
  const st = await bridgeSettled(page, g);
  check(st === 'done', `the example ended in state ${st}: ${await page.textContent('#problem')} ${await page.textContent(PANEL)}`);
  const req = lastPost(w, '/bridges');
  check(req, 'the page sent no bridge request');
  const r = await api('/bridges', req);
  check(r.status === 200, `the API answers the page's request with ${r.status}: ${r.text}`);
  return { req, res: r.json };
}

const cell = (page, kind, col) => page.textContent(`${PANEL} [data-table="bridge-di"] tr[data-interaction="${kind}"] td[data-col="${col}"]`);

// The bridge form's values, by label.
const formValues = (page) => page.evaluate(() => Object.fromEntries(
  [...document.querySelectorAll('#panel-bridge .bridge-form input, #panel-bridge .bridge-form select')]
    .map((el) => [el.labels?.[0]?.textContent ?? el.id, el.value])));

export const CASES = {
  async bridge_example(browser) {
    const { ctx, page, w } = await open(browser);
    const { req, res } = await runExample(page, w);
    // The request: the example's vehicle, road, speed and span.
    check(JSON.stringify(req.vehicle) === JSON.stringify(EXAMPLE.vehicle), `the page sent the vehicle ${JSON.stringify(req.vehicle)}`);
    check(JSON.stringify(req.irregularity) === JSON.stringify(EXAMPLE.irregularity), `the page sent the road ${JSON.stringify(req.irregularity)}`);
    check(req.speed === EXAMPLE.speed, `the page sent the speed ${req.speed}`);
    for (const [k, v] of Object.entries(EXAMPLE.bridge)) check(req.bridge[k] === v, `bridge.${k}: the page sent ${req.bridge[k]}, the example has ${v}`);
    check(req.bridge.history === true && req.curves?.speed && req.curves?.start, `the page asked ${JSON.stringify(req.bridge)} ${JSON.stringify(req.curves)}`);
    const b = res.bridge;
    let compared = 0;

    // The midspan history, in mm, at five samples and the peak.
    const hd = await plotData(page, 'bridge-history');
    check(hd && hd.drawn, 'no history plot');
    const t = b.uncoupled.time;
    const peak = b.uncoupled.midspan.indexOf(Math.max(...b.uncoupled.midspan));
    const peakC = b.coupled.midspan.indexOf(Math.max(...b.coupled.midspan));
    const samples = [0, Math.floor(t.length / 4), Math.floor(t.length / 2), peak, peakC, t.length - 1];
    const series = [
      ['Uncoupled (mm)', b.uncoupled.midspan],
      ['Coupled (mm)', b.coupled.midspan],
      ['Quasi-static (mm)', b.uncoupled.quasi_static],
      ['Static (mm)', t.map(() => b.uncoupled.static_midspan_deflection)],
    ];
    check(hd.x.length === t.length, `the history plot has ${hd.x.length} samples, the API ${t.length}`);
    for (const [label, y] of series) {
      const s = hd.labels.indexOf(label);
      check(s >= 0, `no series ${label} in the history plot (${hd.labels.join(', ')})`);
      for (const i of samples) {
        check(hd.x[i] === t[i], `history x[${i}] = ${hd.x[i]}, the API's time ${t[i]}`);
        check(hd.ys[s][i] === y[i] * 1000, `history ${label} at t = ${t[i]}: plotted ${hd.ys[s][i]}, the API ${y[i]} m`);
        compared++;
      }
    }
    const yLabel = await page.evaluate(() => window.potholed.plotted['bridge-history'].u.axes[1].label);
    check(/down/.test(yLabel) && /\(mm\)/.test(yLabel), `the history's y axis says "${yLabel}"`);

    // The DI table.
    for (const k of ['uncoupled', 'coupled']) {
      for (const [col, want] of [['di', b[k].dynamic_increment], ['peak', b[k].midspan_deflection * 1000],
        ['static', b[k].static_midspan_deflection * 1000], ['peak-time', b[k].peak_time],
        ['smooth-peak', b[k].smooth_road.midspan_deflection * 1000], ['smooth-di', b[k].smooth_road.dynamic_increment]]) {
        const shown = await cell(page, k, col);
        check(near(Number(shown), want, 1e-5), `${k} ${col}: the table says ${shown}, the API ${want}`);
        compared++;
      }
    }
    const diU = Number(await cell(page, 'uncoupled', 'di'));
    const diC = Number(await cell(page, 'coupled', 'di'));
    check(near(diU, 1.74, 0.02) && near(diC, 1.06, 0.02), `DI ${diU} uncoupled, ${diC} coupled; MATH.md section 8 says about 1.74 and 1.06`);

    // DI against speed and against start, with the marker at the request's.
    for (const [name, grid, markX] of [['bridge-di-speed', 'speed', req.speed], ['bridge-di-start', 'start', req.bridge.start]]) {
      const pd = await plotData(page, name);
      const c = b.curves[grid];
      check(pd && pd.drawn, `no plot ${name}`);
      for (const [s, k] of [[0, 'uncoupled'], [1, 'coupled']]) {
        check(pd.labels[s] === (k === 'uncoupled' ? 'Uncoupled' : 'Coupled'), `${name}: series ${s + 1} is ${pd.labels[s]}`);
        for (const j of [0, Math.floor(c.values.length / 2), c.values.length - 1]) {
          const i = at(pd, c.values, j);
          check(pd.x[i] === c.values[j], `${name}: x[${i}] = ${pd.x[i]}, the API's ${grid} ${c.values[j]}`);
          check(pd.ys[s][i] === c[k][j], `${name} ${k} at ${c.values[j]}: plotted ${pd.ys[s][i]}, the API ${c[k][j]}`);
          compared++;
        }
        check(pd.markerIndex !== null && pd.x[pd.markerIndex] === markX, `${name}: the marker is at ${pd.x[pd.markerIndex]}, the request's ${markX}`);
        check(near(pd.ys[s][pd.markerIndex], b[k].dynamic_increment, 1e-9), `${name} ${k}: marker at ${pd.ys[s][pd.markerIndex]}, the DI ${b[k].dynamic_increment}`);
      }
    }

    // The resonances: a row per (mode, harmonic) or per lonely mode.
    const rows = await page.$$eval(`${PANEL} [data-table="bridge-resonances"] tbody tr`, (trs) => trs.map((tr) => ({
      mode: tr.dataset.mode, harmonic: tr.dataset.harmonic ?? null, cells: [...tr.children].map((c) => c.textContent.trim()),
    })));
    const want = b.resonances.flatMap((r) => (r.harmonics.length ? r.harmonics.map((x) => ({ r, x })) : [{ r, x: null }]));
    check(rows.length === want.length, `${rows.length} resonance rows, the API has ${want.length}`);
    want.forEach(({ r, x }, i) => {
      const row = rows[i];
      check(row.cells[0] === `mode ${r.mode}` && near(Number(row.cells[1]), r.frequency_hz, 1e-5), `resonance row ${i + 1}: ${row.cells.join(' | ')}, the API's mode ${r.mode} at ${r.frequency_hz} Hz`);
      if (!x) {
        check(/no vehicle frequency within 10 %/.test(row.cells[2]), `mode ${r.mode}: "${row.cells[2]}"`);
        return;
      }
      check(row.cells[2] === `h${x.harmonic + 1}` && near(Number(row.cells[3]), x.frequency_hz, 1e-5), `mode ${r.mode}: ${row.cells.join(' | ')}, the API's harmonic index ${x.harmonic} at ${x.frequency_hz} Hz`);
      const coef = row.cells.slice(-res.contacts).map(Number);
      x.coefficients.forEach((v, p) => check(near(coef[p], v, 1e-5), `mode ${r.mode} h${x.harmonic + 1} contact ${p + 1}: ${coef[p]}, the API ${v}`));
      compared++;
    });

    // The warnings, and the spectrum's hand-over.
    const warnings = await page.$$eval(`${PANEL} [data-role="bridge-warnings"] li`, (li) => li.map((l) => l.textContent));
    check(JSON.stringify(warnings) === JSON.stringify(res.warnings.map((x) => x.message)), `warnings shown: ${warnings.length}, the API's ${res.warnings.length}`);
    // Every control of the panel is labelled.
    const bare = await unlabelled(page, '#panel-bridge');
    check(bare.length === 0, `controls without a label: ${bare.join(' | ')}`);
    const freqs = await page.evaluate(() => window.potholed.ctx.bridge?.bridge?.frequencies_hz);
    check(JSON.stringify(freqs) === JSON.stringify(b.frequencies_hz), `ctx.bridge holds ${JSON.stringify(freqs)}`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${compared} values equal the API's; DI ${diU} uncoupled, ${diC} coupled; ${want.length} resonance rows; ${warnings.length} warnings`;
  },

  async bridge_csv(browser) {
    const { ctx, page, w } = await open(browser);
    const { req } = await runExample(page, w);
    const { curves, ...noCurves } = req;
    const out = [];
    for (const [label, body, head] of [['Deflection history (CSV)', noCurves, 'time [s]'], ['DI curves (CSV)', req, 'sweep,']]) {
      const [dl] = await Promise.all([page.waitForEvent('download'), page.locator(PANEL).getByRole('button', { name: label }).click()]);
      const got = readFileSync(await dl.path(), 'utf8');
      const api1 = await api('/bridges', body, 'text/csv');
      check(api1.status === 200 && /text\/csv/.test(api1.type), `the API's CSV: ${api1.status} ${api1.type}`);
      check(got.startsWith(head), `${label} starts "${got.slice(0, 40)}"`);
      check(got === api1.text, `${label}: the download (${got.length} bytes) differs from the API's CSV (${api1.text.length} bytes)`);
      const accept = w.posts.filter((p) => p.path === '/bridges').at(-1).accept;
      check(accept === 'text/csv', `${label}: the page asked Accept ${accept}`);
      out.push(`${label} ${got.length} bytes, ${got.split('\r\n').length - 2} rows`);
    }
    check(curves, 'the example has curves');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${out.join('; ')}: equal to the API's byte for byte`;
  },

  async bridge_units_and_share(browser) {
    const { ctx, page, w } = await open(browser);
    const { req, res } = await runExample(page, w);
    await page.getByLabel('km/h', { exact: true }).check();
    const c = res.bridge.curves.speed;
    const pd = await plotData(page, 'bridge-di-speed');
    for (let j = 0; j < c.values.length; j++) {
      const i = at(pd, c.values, j);
      check(pd.x[i] === c.values[j] * 3.6, `km/h: x[${i}] = ${pd.x[i]}, the API's speed ${c.values[j]} m/s * 3.6 = ${c.values[j] * 3.6}`);
      check(pd.ys[0][i] === c.uncoupled[j], `km/h: the DI at ${pd.x[i]} km/h is ${pd.ys[0][i]}, the API ${c.uncoupled[j]}`);
    }
    check(pd.x[pd.markerIndex] === req.speed * 3.6, `km/h: the marker at ${pd.x[pd.markerIndex]}`);
    const xLabel = await page.evaluate(() => window.potholed.plotted['bridge-di-speed'].u.axes[0].label);
    check(/km\/h/.test(xLabel), `the DI vs speed axis says "${xLabel}"`);
    const form = await formValues(page);
    check(form['DI vs speed: from (km/h)'] === String(req.curves.speed.min * 3.6), `the speed grid field shows ${JSON.stringify(form)}`);
    const diCells = [await cell(page, 'uncoupled', 'di'), await cell(page, 'coupled', 'di')];

    // A fresh page at the same address: the same form, request and answer.
    await page.waitForFunction(() => window.location.hash.length > 3);
    const url = page.url();
    const second = await open(browser);
    const p2 = second.page;
    await p2.goto(url);
    await settled(p2, 0);
    const st = await bridgeSettled(p2, 0);
    check(st === 'done', `the link's bridge ended in ${st}: ${await p2.textContent(PANEL)}`);
    const form2 = await formValues(p2);
    check(JSON.stringify(form2) === JSON.stringify(form), `the form after the link: ${JSON.stringify(form2)}, before ${JSON.stringify(form)}`);
    const req2 = lastPost(second.w, '/bridges');
    check(JSON.stringify(req2) === JSON.stringify(req), `the link sent ${JSON.stringify(req2).slice(0, 300)}, the page had sent ${JSON.stringify(req).slice(0, 300)}`);
    const diCells2 = [await cell(p2, 'uncoupled', 'di'), await cell(p2, 'coupled', 'di')];
    check(JSON.stringify(diCells2) === JSON.stringify(diCells), `DI after the link ${diCells2}, before ${diCells}`);
    const tab = await p2.getAttribute('[data-tab="bridge"]', 'aria-selected');
    check(tab === 'true', 'the link did not open the bridge tab');
    check(w.errors.length === 0, w.errors.join('; '));
    check(second.w.errors.length === 0, second.w.errors.join('; '));
    await second.ctx.close();
    await ctx.close();
    return `km/h axis "${xLabel}" = the API's speeds * 3.6; the link restored ${Object.keys(form).length} fields, sent the same request and shows DI ${diCells2.join(', ')}`;
  },

  async bridge_error(browser) {
    const { ctx, page, w } = await open(browser, { expectStatus: [422] });
    await load(page);
    await page.click('[data-tab="bridge"]');
    const g = await bridgeGen(page);
    const span = page.locator(PANEL).getByLabel(/^Span L/);
    await span.fill('-1');
    await span.press('Enter');
    const st = await bridgeSettled(page, g);
    check(st === 'error', `a span of -1 ended in state ${st}`);
    const req = lastPost(w, '/bridges');
    check(req?.bridge?.span === -1, `the page sent ${JSON.stringify(req?.bridge)}`);
    const r = await api('/bridges', req);
    check(r.status === 422, `the API answers ${r.status}`);
    const item = r.json.errors.find((e) => e.pointer === '/bridge/span');
    check(item, `the API's problem names no /bridge/span: ${r.text}`);
    const { text, invalid } = await fieldError(page, PANEL, 'Span L');
    check(text.includes(item.message), `by the span: "${text}", the API says "${item.message}"`);
    check(invalid === 'true', 'the span field is not aria-invalid');
    const box = await page.textContent('#problem');
    check(await page.isVisible('#problem') && box.includes(r.json.title), `the problem box says "${box}", the API's title is "${r.json.title}"`);
    // Fixed, the error goes away.
    const g2 = await bridgeGen(page);
    await span.fill('10');
    await page.locator(PANEL).getByRole('button', { name: 'Compute the bridge' }).click();
    const st2 = await bridgeSettled(page, g2);
    check(st2 === 'done', `span 10 ended in ${st2}`);
    check(await span.getAttribute('aria-invalid') === null && !(await page.isVisible('#problem')), 'the refusal is still shown after the fix');
    // Too many curve points for the server's work bound: its message (at
    // the document's root, no field of ours) in the box and in the panel.
    const g3 = await bridgeGen(page);
    await page.locator(PANEL).getByLabel(/^DI vs speed: points/).fill('60');
    await page.locator(PANEL).getByRole('button', { name: 'Compute the bridge' }).click();
    check(await bridgeSettled(page, g3) === 'error', 'sixty speed points were not refused');
    const big = await api('/bridges', lastPost(w, '/bridges'));
    check(big.status === 422 && big.json.type.endsWith('limit-exceeded'), `the API answers ${big.status} ${big.json?.type}`);
    const box3 = await page.textContent('#problem');
    const note3 = await page.textContent(`${PANEL} [data-role="bridge-note"]`);
    check(box3.includes(big.json.detail) && note3.includes(big.json.detail), `the limit: box "${box3}", panel "${note3}", the API "${big.json.detail}"`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `span -1: "${item.message}" by the field and "${r.json.title}" above; span 10 clears it; 60 speed points: "${big.json.detail}"`;
  },

  async bridge_layout(browser) {
    const out = [];
    // What sticks out of the viewport (the document) or of the bridge
    // panel (its tables' boxes, figures and form), and which elements
    // outside the panel make the document wider than the window.
    const measure = (page) => page.evaluate(() => {
      const panelEl = document.getElementById('panel-bridge');
      const panel = panelEl.getBoundingClientRect();
      const boxes = [...panelEl.querySelectorAll('.scroll, figure.plot, .bridge-grid, .bridge-results > *')]
        .map((el) => ({ what: `${el.tagName}.${el.className}`, left: el.getBoundingClientRect().left, right: el.getBoundingClientRect().right }));
      const wide = [...document.querySelectorAll('body *')]
        .filter((el) => el.getBoundingClientRect().right > window.innerWidth + 1 && !el.parentElement.closest('.scroll'))
        .map((el) => ({ what: `${el.tagName}#${el.id}.${el.className}`, right: Math.round(el.getBoundingClientRect().right), inPanel: panelEl.contains(el) }));
      return {
        scroll: document.documentElement.scrollWidth, inner: window.innerWidth, panelLeft: panel.left, panelRight: panel.right,
        out: boxes.filter((b) => b.right > panel.right + 1 || b.left < panel.left - 1),
        panelWide: panel.right > window.innerWidth + 1 || wide.some((x) => x.inPanel),
        outside: wide.filter((x) => !x.inPanel && !x.what.startsWith('SECTION#panel-')),
      };
    });
    for (const width of [1280, 400]) {
      const { ctx, page, w } = await open(browser);
      await page.setViewportSize({ width, height: 900 });
      await runExample(page, w);
      await page.waitForTimeout(100); // the charts redraw at the panel's width on the next frame
      const m = await measure(page);
      check(m.out.length === 0, `${width} px: boxes stick out of the bridge panel (${m.panelLeft}..${m.panelRight}): ${JSON.stringify(m.out)}`);
      check(!m.panelWide, `${width} px: the bridge panel is wider than the window`);
      const file = join(opt.out, `bridge-${width}.png`);
      await page.screenshot({ path: file, fullPage: true });
      check(m.scroll <= m.inner, `${width} px: the document is ${m.scroll} px wide in ${m.inner}: ${JSON.stringify(m.outside.slice(0, 3))}`);
      const detail = `${width} px: document ${m.scroll} px`;
      check(w.errors.length === 0, w.errors.join('; '));
      await ctx.close();
      out.push(`${detail}, ${file}`);
    }
    return out.join('; ');
  },
  // The vehicle select follows the fleet: B chosen, then removed, falls
  // back to A (and the bridge is computed again for A); EI instead of f1
  // is sent alone; a refused scenario or a matrices vehicle without
  // gravity DOFs leaves a one-line note instead of results.
  async bridge_fallback(browser) {
    const { ctx, page, w } = await open(browser, { expectStatus: [422] });
    await load(page);
    let g = await generation(page);
    await page.click('#add-vehicle');
    check(await settled(page, g) === 'done', 'the fleet of two was not computed');
    await page.click('[data-tab="bridge"]');
    const sel = page.locator(PANEL).getByLabel('Vehicle', { exact: true });
    check(JSON.stringify(await sel.evaluate((s) => [...s.options].map((o) => o.value))) === '["A","B"]', 'the vehicle select does not list A and B');
    await sel.selectOption('B');
    let bg = await bridgeGen(page);
    await page.locator(PANEL).getByRole('button', { name: 'Compute the bridge' }).click();
    check(await bridgeSettled(page, bg) === 'done', `vehicle B's bridge: ${await page.textContent('#problem')}`);
    const coefB = w.posts.filter((p) => p.path === '/coefficients').map((p) => p.body).at(-1);
    const reqB = lastPost(w, '/bridges');
    check(JSON.stringify(reqB.vehicle) === JSON.stringify(coefB.vehicle), 'the bridge did not carry vehicle B');
    // B leaves the fleet: the panel computes again, for A.
    bg = await bridgeGen(page);
    g = await generation(page);
    await page.getByRole('button', { name: 'Remove vehicle B' }).click();
    await settled(page, g);
    check(await bridgeSettled(page, bg) === 'done', 'no bridge after B left');
    check(await sel.inputValue() === 'A', `the select holds ${await sel.inputValue()} after B left`);
    const coefA = lastPost(w, '/coefficients');
    const reqA = lastPost(w, '/bridges');
    check(JSON.stringify(reqA.vehicle) === JSON.stringify(coefA.vehicle) && reqA.speed === coefA.speed, 'the bridge after B left did not carry A');
    // EI instead of the frequency: the answer's own EI gives the same span.
    const resA = (await api('/bridges', reqA)).json;
    await page.locator(PANEL).getByLabel('Stiffness given as').selectOption('rigidity');
    await page.locator(PANEL).getByLabel(/^Flexural rigidity EI/).fill(String(resA.bridge.flexural_rigidity));
    bg = await bridgeGen(page);
    await page.locator(PANEL).getByRole('button', { name: 'Compute the bridge' }).click();
    check(await bridgeSettled(page, bg) === 'done', 'no bridge with EI');
    const reqEI = lastPost(w, '/bridges');
    check(reqEI.bridge.flexural_rigidity === resA.bridge.flexural_rigidity && !('frequency_hz' in reqEI.bridge), `EI sent as ${JSON.stringify(reqEI.bridge)}`);
    const resEI = (await api('/bridges', reqEI)).json;
    const diEI = Number(await cell(page, 'uncoupled', 'di'));
    check(near(diEI, resEI.bridge.uncoupled.dynamic_increment, 1e-5) && near(resEI.bridge.frequencies_hz[0], resA.bridge.frequencies_hz[0], 1e-9),
      `with EI: DI ${diEI}, the API ${resEI.bridge.uncoupled.dynamic_increment}; f1 ${resEI.bridge.frequencies_hz[0]}`);
    // A scenario the server refuses: a note, no stale results.
    bg = await bridgeGen(page);
    g = await generation(page);
    await page.locator('#scenario').getByLabel(/^Speed v/).fill('-5');
    await page.click('#compute');
    check(await settled(page, g) === 'error', 'a speed of -5 was not refused');
    await page.waitForFunction(() => document.getElementById('panel-bridge').dataset.state === 'note');
    const noteText = await page.textContent(`${PANEL} [data-role="bridge-note"]`);
    check(await page.locator(`${PANEL} [data-table]`).count() === 0, 'the refused scenario left the bridge tables');
    // A matrices vehicle without gravity DOFs: the note says why.
    g = await generation(page);
    await page.locator('#scenario').getByLabel(/^Speed v/).fill('20');
    // Vehicle A folded when B was added: unfold it, as a person would.
    if (!(await page.locator('#vehicle-box-A').getAttribute('open') !== null)) await page.click('#vehicle-box-A > summary');
    await page.locator('#vehicle-A').getByLabel(/^Model/).selectOption('matrices');
    const ed = page.locator('#vehicle-A').getByLabel(/^Vehicle as JSON/);
    const v = JSON.parse(await ed.inputValue());
    delete v.gravity_dofs;
    await ed.fill(JSON.stringify(v));
    await page.click('#compute');
    await page.waitForFunction((x) => Number(document.getElementById('results').dataset.generation) > x && document.body.dataset.state === 'done', g);
    bg = await bridgeGen(page);
    await page.locator(PANEL).getByRole('button', { name: 'Compute the bridge' }).click();
    check(await bridgeSettled(page, bg) === 'note', 'a matrices vehicle without gravity DOFs was sent to the bridge');
    const noteM = await page.textContent(`${PANEL} [data-role="bridge-note"]`);
    check(/gravity/.test(noteM), `the note says "${noteM}"`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `B then A after B left; EI ${resA.bridge.flexural_rigidity} alone gives DI ${diEI}; notes: "${noteText}" / "${noteM}"`;
  },
};
