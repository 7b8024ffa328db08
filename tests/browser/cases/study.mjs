// The study tab: a parameter study of a fleet vehicle's member (the
// paper's Fig. 12 in one click), its plots and table against the API's own
// answer to the request the page sent, the CSV, a refused damped vehicle,
// the shared link and the layout.

import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { opt, check, near, api, open, settled, generation, load, plotData, fieldError, lastPost, unlabelled } from '../lib.mjs';

const P = '#panel-study';
const studyGen = (page) => page.evaluate(() => Number(document.querySelector('#panel-study').dataset.generation ?? 0));

// Waits for the study after generation g to finish; its state.
async function studied(page, g) {
  await page.waitForFunction((n) => {
    const r = document.querySelector('#panel-study');
    return (r.dataset.state === 'done' || r.dataset.state === 'error') && Number(r.dataset.generation) > n;
  }, g, { timeout: 20000 });
  return page.evaluate(() => document.querySelector('#panel-study').dataset.state);
}

async function openStudy(page) {
  await page.click('[data-tab="study"]');
}

// The frequency plot, each contact's load plot and the table against res
// (the API's answer): every value, every mode.  Returns the count compared.
async function checkStudy(page, res) {
  let compared = 0;
  const n = res.frequencies_hz[0].length;
  const fd = await plotData(page, 'study-freq');
  check(fd && fd.drawn, 'no frequency plot');
  check(JSON.stringify(fd.x) === JSON.stringify(res.values), `frequency plot x ${fd.x}, the API's values ${res.values}`);
  check(fd.ys.length === n, `frequency plot: ${fd.ys.length} curves, the API has ${n} modes`);
  for (let j = 0; j < n; j++) {
    check(fd.labels[j].startsWith(`mode ${j + 1}`), `frequency curve ${j}: label ${fd.labels[j]}`);
    res.values.forEach((v, k) => {
      check(fd.ys[j][k] === res.frequencies_hz[k][j], `frequency of mode ${j + 1} at ${v}: plotted ${fd.ys[j][k]}, the API ${res.frequencies_hz[k][j]}`);
      compared++;
    });
  }
  for (let p = 0; p < res.contacts; p++) {
    const name = `study-c${p + 1}-loads`;
    const pd = await plotData(page, name);
    check(pd && pd.drawn, `no plot ${name}`);
    check(JSON.stringify(pd.x) === JSON.stringify(res.values), `${name}: x ${pd.x}, the API's values ${res.values}`);
    const want = [
      ...Array.from({ length: n }, (_, j) => [`mode ${j + 1}`, res.mode_coefficients.map((c) => c[j][p])]),
      ['peak bound', res.peak_bound.map((b) => b[p])],
      ['rms', res.rms.map((b) => b[p])],
    ];
    check(pd.ys.length === want.length, `${name}: ${pd.ys.length} curves, want ${want.length}`);
    want.forEach(([label, y], s) => {
      check(pd.labels[s].startsWith(label), `${name} curve ${s}: label ${pd.labels[s]}, want ${label}`);
      y.forEach((v, k) => {
        check(pd.ys[s][k] === v, `${name} ${label} at ${res.values[k]}: plotted ${pd.ys[s][k]}, the API ${v}`);
        compared++;
      });
    });
  }
  // The table: one row a value, its frequencies, peak bound and rms.
  const rows = await page.$$eval('[data-table="study"] tbody tr', (trs) => trs.map((tr) => [...tr.children].map((c) => c.textContent)));
  check(rows.length === res.values.length, `table: ${rows.length} rows, the API has ${res.values.length} values`);
  rows.forEach((cells, k) => {
    const nums = [res.values[k], ...res.frequencies_hz[k], ...res.peak_bound[k], ...res.rms[k]];
    nums.forEach((v, i) => {
      check(near(Number(cells[i]), v, 1e-5), `table row ${k + 1} cell ${i + 1}: ${cells[i]}, the API ${v}`);
      compared++;
    });
    const nw = res.warnings[k].length;
    check(nw ? cells.at(-1).startsWith(`${nw} warning`) : cells.at(-1) === 'none', `row ${k + 1} warnings: ${cells.at(-1)}, the API has ${nw}`);
  });
  return compared;
}

// Fig. 12 clicked and studied: the request and the API's answer.
async function fig12(page, w) {
  await openStudy(page);
  const g = await studyGen(page);
  await page.click('[data-test="study-fig12"]');
  const st = await studied(page, g);
  check(st === 'done', `the study ended in ${st}: ${await page.textContent(P)}`);
  const req = lastPost(w, '/studies');
  check(req, 'no study was requested');
  const res = (await api('/studies', req)).json;
  return { req, res };
}

export const CASES = {
  async study_fig12(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const { req, res } = await fig12(page, w);
    const example = JSON.parse(readFileSync(new URL('../../../examples/study-air-steel.json', import.meta.url), 'utf8'));
    check(JSON.stringify(req.vehicle) === JSON.stringify(example.vehicle), `vehicle sent ${JSON.stringify(req.vehicle)}`);
    check(JSON.stringify(req.study.pointers) === JSON.stringify(example.study.pointers) && req.study.min === 2e6 &&
      req.study.max === 8e6 && req.study.points === 7, `study sent ${JSON.stringify(req.study)}`);
    check(!('curves' in req), 'the study request has curves');
    check(res.values.length === 7, `the API has ${res.values.length} values`);
    const compared = await checkStudy(page, res);
    // The marks of the steel and the air suspension.
    const marks = await page.evaluate(() => window.potholed.plotted['study-freq'].spec.vlines.map((m) => m.x).sort((a, b) => a - b));
    check(JSON.stringify(marks) === JSON.stringify([4e6, 8e6]), `marks at ${marks}`);
    // The sentence: the higher mode's coefficient at 4e6 over that at 8e6.
    const i4 = res.values.indexOf(4e6);
    const i8 = res.values.indexOf(8e6);
    const ratio = res.mode_coefficients[i4][1][0] / res.mode_coefficients[i8][1][0];
    const pct = `+${((ratio - 1) * 100).toFixed(1)} %`;
    const text = await page.textContent('[data-test="study-halved"]');
    check(text.includes(pct) && pct === '+15.2 %', `the sentence says "${text}", the API's numbers give ${pct}`);
    const kN = (v) => `${Number((v / 1000).toPrecision(3))} kN`;
    check(text.includes(kN(res.mode_coefficients[i8][1][0])) && text.includes(kN(res.mode_coefficients[i4][1][0])),
      `the sentence "${text}" lacks ${kN(res.mode_coefficients[i8][1][0])} or ${kN(res.mode_coefficients[i4][1][0])}`);
    const fd = await plotData(page, 'study-freq');
    check(/body bounce/.test(fd.labels[0]) && /axle hop/.test(fd.labels[1]), `mode names: ${fd.labels}`);
    // The speed in the page's unit.
    check((await page.textContent('[data-test="study-summary"]')).includes('at 20 m/s'), 'no speed in m/s in the summary');
    await page.check('input[name="speed-unit"][value="km/h"]');
    await page.waitForFunction(() => document.querySelector('[data-test="study-summary"]')?.textContent.includes('at 72 km/h'), null, { timeout: 5000 });
    await page.click('[data-tab="study"]');
    // Every control of the panel has a label.
    const bare = await unlabelled(page, '#panel-study');
    check(bare.length === 0, `controls without a label: ${bare.join(' | ')}`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${compared} shown values equal the API's; marks at 4e6 and 8e6; "${pct}" from the API's coefficients`;
  },

  async study_axles_together(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'half-car');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await openStudy(page);
    await page.locator(P).getByLabel('Member to vary').selectOption({ label: 'Suspension stiffness, both axles (N/m)' });
    const from = await page.locator(P).getByLabel(/^From/).inputValue();
    check(from === '1e6', `the range starts at ${from}, a quarter of the axles' 4e6`);
    const sg = await studyGen(page);
    await page.locator(P).getByLabel(/^Points/).press('Enter');
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const req = lastPost(w, '/studies');
    check(JSON.stringify(req.study.pointers) === JSON.stringify(['/vehicle/axles/0/suspension_stiffness', '/vehicle/axles/1/suspension_stiffness']),
      `pointers sent: ${JSON.stringify(req.study.pointers)}`);
    const res = (await api('/studies', req)).json;
    check(res.contacts === 2, `the API has ${res.contacts} contacts`);
    const compared = await checkStudy(page, res);
    const marks = await page.evaluate(() => window.potholed.plotted['study-freq'].spec.vlines.map((m) => m.x));
    check(JSON.stringify(marks) === '[4000000]', `marks at ${marks}`);
    await page.locator(P).screenshot({ path: join(opt.out, 'study-half-car.png') });
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `both axles' suspension_stiffness sent; ${compared} shown values of ${res.values.length} values and 2 contacts equal the API's`;
  },

  async study_csv(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const { req } = await fig12(page, w);
    const [dl] = await Promise.all([
      page.waitForEvent('download'),
      page.locator(P).getByRole('button', { name: 'Download the table as CSV' }).click(),
    ]);
    const got = readFileSync(await dl.path(), 'utf8');
    const want = await api('/studies', req, 'text/csv');
    check(/text\/csv/.test(want.type), `the API answered ${want.type}`);
    check(got === want.text, `the download differs from the API's CSV:\n${got.slice(0, 300)}\n---\n${want.text.slice(0, 300)}`);
    const csvPost = w.posts.filter((p) => p.path === '/studies' && /text\/csv/.test(p.accept ?? '')).at(-1);
    check(csvPost && JSON.stringify(csvPost.body) === JSON.stringify(req), 'the CSV was asked for another request');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${got.split('\r\n').filter(Boolean).length} CSV lines equal the API's byte for byte`;
  },

  async study_damped_refused(browser) {
    const { ctx, page, w } = await open(browser, { expectStatus: [422] });
    await load(page);
    const damping = page.locator('#vehicle-A').getByLabel(/^Suspension damping/);
    check(await damping.isVisible(), 'this daemon shows no damping field');
    await damping.fill('20000');
    const g = await generation(page);
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await openStudy(page);
    const sg = await studyGen(page);
    await page.locator(P).getByRole('button', { name: 'Run the study' }).click();
    check(await studied(page, sg) === 'error', 'the damped vehicle was not refused');
    const req = lastPost(w, '/studies');
    const res = await api('/studies', req);
    check(res.status === 422, `the API answered ${res.status}`);
    const item = res.json.errors.find((e) => e.pointer === '/vehicle');
    check(item, `no error at /vehicle: ${res.text}`);
    const by = await fieldError(page, P, 'Vehicle');
    check(by.text.includes(item.message) && by.invalid === 'true', `by the vehicle control: "${by.text}" (invalid ${by.invalid}), the API says "${item.message}"`);
    check(/without dampers/.test(by.text), `no plain word on the dampers: ${by.text}`);
    const box = await page.textContent('#problem');
    check(await page.isVisible('#problem') && box.includes(res.json.detail), `the problem box says "${box}", the API's detail "${res.json.detail}"`);
    check(!/null/.test(box), `the problem box says "${box}"`);
    check(await page.locator('[data-plot="study-freq"]').count() === 0, 'a plot is shown for a refused study');
    await page.locator('#results').screenshot({ path: join(opt.out, 'study-damped.png') });
    // The damping cleared and the scenario computed again: the study is
    // asked again, and the message goes.
    const sg2 = await studyGen(page);
    const g2 = await generation(page);
    await damping.fill('');
    await page.click('#compute');
    check(await settled(page, g2) === 'done', await page.textContent('#status'));
    check(await studied(page, sg2) === 'done', `the undamped vehicle's study: ${await page.textContent(P)}`);
    const after = await fieldError(page, P, 'Vehicle');
    check(after.text.trim() === '' && after.invalid === null, `after the fix the vehicle control says "${after.text}"`);
    check(!(await page.isVisible('#problem')), 'the problem box is still shown');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `"${item.message}" by the vehicle control, with the plain note, and in the problem box; gone, and the study drawn, once the damping is cleared`;
  },

  async study_share(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const { req, res } = await fig12(page, w);
    await page.locator(P).getByLabel(/^Points/).fill('5');
    await page.locator(P).getByLabel(/^Spacing/).selectOption('log');
    let sg = await studyGen(page);
    await page.locator(P).getByRole('button', { name: 'Run the study' }).click();
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const req2 = lastPost(w, '/studies');
    check(req2.study.points === 5 && req2.study.scale === 'log', `second study sent ${JSON.stringify(req2.study)}`);
    const url = page.url();
    check(url.includes('#'), `no fragment in ${url}`);
    const again = await open(browser);
    await again.page.goto(url);
    await settled(again.page, 0);
    await again.page.waitForFunction(() => document.querySelector('#panel-study').dataset.state === 'done', null, { timeout: 20000 });
    const req3 = lastPost(again.w, '/studies');
    check(JSON.stringify(req3) === JSON.stringify(req2), `the link sent ${JSON.stringify(req3?.study)}, the page ${JSON.stringify(req2.study)}`);
    check(await again.page.isVisible('[data-plot="study-freq"]'), 'the study tab is not shown after the link');
    const res2 = (await api('/studies', req2)).json;
    const compared = await checkStudy(again.page, res2);
    const logX = await again.page.evaluate(() => window.potholed.plotted['study-freq'].spec.logX);
    check(logX === true, 'a log study is not drawn on a log x axis');
    check(res.values.length === 7, 'first study');
    check(w.errors.length === 0, w.errors.join('; '));
    check(again.w.errors.length === 0, again.w.errors.join('; '));
    await again.ctx.close();
    await ctx.close();
    return `the link sent the same study (${req.study.points} then ${req2.study.points} log points); ${compared} values redrawn equal the API's`;
  },

  // The scenario computed again redoes the study with the new vehicle; a
  // member the new vehicle lacks is said, and nothing stale is drawn.
  async study_recompute(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await fig12(page, w);
    let sg = await studyGen(page);
    let g = await generation(page);
    await page.locator('#vehicle-A').getByLabel(/^Suspension stiffness/).fill('6e6');
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const req = lastPost(w, '/studies');
    check(req.vehicle.suspension_stiffness === 6e6 && req.study.min === 2e6 && req.study.max === 8e6,
      `the study after the change sent ${JSON.stringify(req.vehicle)} ${JSON.stringify(req.study)}`);
    const res = (await api('/studies', req)).json;
    const compared = await checkStudy(page, res);
    const marks = await page.evaluate(() => window.potholed.plotted['study-freq'].spec.vlines.map((m) => m.x).sort((a, b) => a - b));
    check(JSON.stringify(marks) === JSON.stringify([4e6, 6e6]), `marks at ${marks}`);
    // Vehicle A becomes a half car, the study both axles' suspension; then
    // a quarter car again: it has no axles.
    g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'half-car');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await page.locator(P).getByLabel('Member to vary').selectOption({ label: 'Suspension stiffness, both axles (N/m)' });
    sg = await studyGen(page);
    await page.locator(P).getByRole('button', { name: 'Run the study' }).click();
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const posts = w.posts.length;
    g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'quarter-steel');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    const note = await page.textContent('[data-test="study-note"]');
    check(note.includes('has no "suspension stiffness, both axles" any more'), `the note says "${note}"`);
    check(await page.locator('[data-plot="study-freq"]').count() === 0, 'the half car\'s study is still drawn');
    check(!w.posts.slice(posts).some((p) => p.path === '/studies'), 'a study was sent for a member the vehicle lacks');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `the changed vehicle was studied again (${compared} values equal the API's, marks at 4e6 and 6e6); the lost member is said: "${note}"`;
  },

  // A matrices vehicle: the member is a JSON Pointer typed in.
  async study_matrices(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.locator('#vehicle-A').getByLabel(/^Model/).selectOption('matrices');
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await openStudy(page);
    const field = page.locator(P).getByLabel(/^Members to vary/);
    check(await field.inputValue() === '/vehicle/contact_stiffness/0/0', `the pointer field holds ${await field.inputValue()}`);
    await page.locator(P).getByLabel(/^Spacing/).selectOption('log');
    const sg = await studyGen(page);
    await field.press('Enter');
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const req = lastPost(w, '/studies');
    check(JSON.stringify(req.study.pointers) === '["/vehicle/contact_stiffness/0/0"]' && req.study.scale === 'log', `sent ${JSON.stringify(req.study)}`);
    const res = (await api('/studies', req)).json;
    const compared = await checkStudy(page, res);
    check(await page.evaluate(() => window.potholed.plotted['study-freq'].spec.logX), 'a log study on a linear x axis');
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${compared} values of the matrices vehicle's study equal the API's`;
  },

  // A deeper pothole: the peak bound passes the static load at every
  // value, and each row lists the API's warnings.
  async study_warnings(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await fig12(page, w);
    const sg = await studyGen(page);
    const g = await generation(page);
    await page.locator('#irregularities').getByLabel(/^Depth/).first().fill('0.02');
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const req = lastPost(w, '/studies');
    check(req.irregularity.depth === 0.02, `the study sent ${JSON.stringify(req.irregularity)}`);
    const res = (await api('/studies', req)).json;
    const total = res.warnings.reduce((a, l) => a + l.length, 0);
    check(total > 0, 'the API gives no warning for this study');
    const compared = await checkStudy(page, res);
    const shown = await page.$$eval('[data-table="study"] tbody tr', (trs) => trs.map((tr) => [...tr.querySelectorAll('li')].map((li) => li.textContent)));
    res.warnings.forEach((ws, k) => {
      check(JSON.stringify(shown[k]) === JSON.stringify(ws.map((x) => x.message)), `row ${k + 1}: warnings ${JSON.stringify(shown[k])}, the API ${JSON.stringify(ws.map((x) => x.message))}`);
    });
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${total} warnings listed as the API's, ${compared} values equal`;
  },

  // The study of vehicle B, then B removed from the fleet: the study is of
  // A again, and the note says why.
  async study_vehicle_gone(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await fig12(page, w);
    await page.locator(P).getByLabel('Vehicle', { exact: true }).selectOption('B');
    const from = await page.locator(P).getByLabel(/^From/).inputValue();
    let sg = await studyGen(page);
    await page.locator(P).getByRole('button', { name: 'Run the study' }).click();
    check(await studied(page, sg) === 'done', await page.textContent(P));
    let req = lastPost(w, '/studies');
    check(req.vehicle.suspension_stiffness === 4e6, `the study of B sent ${JSON.stringify(req.vehicle)}`);
    // The range not typed follows the member: a quarter of B's 4e6 to 4e6.
    check(from === '1e6' && req.study.min === 1e6 && req.study.max === 4e6, `the range starts at ${from}`);
    sg = await studyGen(page);
    const g = await generation(page);
    await page.locator('#vehicle-box-B summary').click();
    await page.getByRole('button', { name: 'Remove vehicle B' }).click();
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    check(await studied(page, sg) === 'done', await page.textContent(P));
    req = lastPost(w, '/studies');
    check(req.vehicle.suspension_stiffness === 8e6 && req.study.min === 2e6, `after B left the study sent ${JSON.stringify(req.vehicle)} ${JSON.stringify(req.study)}`);
    const note = await page.textContent('[data-test="study-note"]');
    check(/Vehicle B is no longer in the scenario/.test(note), `the note says "${note}"`);
    const res = (await api('/studies', req)).json;
    const compared = await checkStudy(page, res);
    const marks = await page.evaluate(() => window.potholed.plotted['study-freq'].spec.vlines.map((m) => m.x));
    check(JSON.stringify(marks) === '[8000000]', `marks at ${marks}`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `B studied, then A when B left ("${note}"); ${compared} values equal the API's`;
  },

  // Two equal wheels: one repeated frequency at every value, reported as a
  // group (its load in its first mode, 0 in the other), and said so.
  async study_groups(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.locator('#vehicle-A').getByLabel(/^Model/).selectOption('matrices');
    const twin = {
      model: 'matrices', mass: [[4000, 0], [0, 4000]], free_stiffness: [[0, 0], [0, 0]], sensor: [[1, 0], [0, 1]],
      contact_stiffness: [[2.4e7, 0], [0, 2.4e7]], contact_positions: [0, 3],
    };
    await page.locator('#vehicle-A').getByLabel('Vehicle as JSON').fill(JSON.stringify(twin));
    await page.click('#compute');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await openStudy(page);
    await page.locator(P).getByLabel(/^Members to vary/).fill('/vehicle/mass/0/0 /vehicle/mass/1/1');
    // Leaving the field fills the range by default (a quarter of the mass to the mass).
    await page.locator(P).getByLabel(/^Members to vary/).press('Tab');
    check(await page.locator(P).getByLabel(/^From/).inputValue() === '1000', 'no default range for the masses');
    await page.locator(P).getByLabel(/^From/).fill('1000');
    await page.locator(P).getByLabel(/^To/).fill('4000');
    await page.locator(P).getByLabel(/^Points/).fill('4');
    const sg = await studyGen(page);
    await page.locator(P).getByLabel(/^Points/).press('Enter');
    check(await studied(page, sg) === 'done', `${await page.textContent(P)} ${JSON.stringify(lastPost(w, '/studies'))} ${(await api('/studies', lastPost(w, '/studies'))).text}`);
    const req = lastPost(w, '/studies');
    check(JSON.stringify(req.study) === JSON.stringify({ pointers: ['/vehicle/mass/0/0', '/vehicle/mass/1/1'], min: 1000, max: 4000, points: 4, scale: 'linear' }),
      `sent ${JSON.stringify(req.study)}`);
    const res = (await api('/studies', req)).json;
    check(res.groups.every((gr) => gr[1] === 0), `the API's groups ${JSON.stringify(res.groups)}`);
    const compared = await checkStudy(page, res);
    const cap = await page.textContent('[data-plot="study-c1-loads"] figcaption');
    check(/reported together/.test(cap), `the caption says "${cap}"`);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `a repeated frequency at every value: ${compared} values equal the API's, the caption says so`;
  },

  // The tractor with semitrailer: the trailer's three axles together.
  async study_trailer_axles(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    const g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'tractor-semitrailer');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await openStudy(page);
    const labels = await page.locator(P).getByLabel('Member to vary').locator('option').allTextContents();
    for (const want of ['Tractor mass (kg)', 'Trailer pitch inertia (kg m²)', 'Suspension stiffness, all tractor axles (N/m)', 'Axle 5 (trailer): tyre stiffness (N/m)']) {
      check(labels.includes(want), `no member "${want}" among ${labels.join('; ')}`);
    }
    await page.locator(P).getByLabel('Member to vary').selectOption({ label: 'Suspension stiffness, all trailer axles (N/m)' });
    const sg = await studyGen(page);
    await page.locator(P).getByRole('button', { name: 'Run the study' }).click();
    check(await studied(page, sg) === 'done', await page.textContent(P));
    const req = lastPost(w, '/studies');
    check(JSON.stringify(req.study.pointers) === JSON.stringify([2, 3, 4].map((i) => `/vehicle/axles/${i}/suspension_stiffness`)) &&
      req.study.min === 7.5e5 / 4 && req.study.max === 7.5e5, `sent ${JSON.stringify(req.study)}`);
    const res = (await api('/studies', req)).json;
    check(res.contacts === 5, `the API has ${res.contacts} contacts`);
    await page.locator(P).screenshot({ path: join(opt.out, 'study-tractor.png') });
    const compared = await checkStudy(page, res);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `the trailer's 3 axles varied together: ${compared} values of 8 modes and 5 contacts equal the API's`;
  },

  async study_layout(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await fig12(page, w);
    const out = [];
    for (const width of [1280, 400]) {
      await page.setViewportSize({ width, height: 900 });
      await page.waitForTimeout(300);
      // The panel's plots are drawn again at the new width when shown again.
      await page.click('[data-tab="overview"]');
      await openStudy(page);
      const o = await page.evaluate(() => ({ sw: document.documentElement.scrollWidth, iw: window.innerWidth }));
      check(o.sw <= o.iw, `at ${width} px the document is ${o.sw} px wide`);
      const file = join(opt.out, `study-${width}.png`);
      await page.screenshot({ path: file, fullPage: true });
      out.push(file);
      // The panel alone, to look at it at full size.
      await page.locator(P).screenshot({ path: join(opt.out, `study-panel-${width}.png`) });
    }
    await page.setViewportSize({ width: 1300, height: 1000 });
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `no horizontal overflow at 1280 and 400 px; ${out.join(', ')}`;
  },
};
