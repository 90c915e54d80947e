// End-to-end test of the preview page in headless Chromium (Debian's
// /usr/bin/chromium driven by playwright-core; no browser download).
//
//   BASE_URL=http://127.0.0.1:8080 node preview.test.mjs
//
// Env: BASE_URL (required), SCREENSHOT (where to save a picture mid-walk),
// CHROMIUM (default /usr/bin/chromium), MOTIONSMITH_API_TOKEN (if the server
// has one). Checks whose endpoint the server does not offer yet are skipped,
// and say so; the last line reads "N passed, N failed, N skipped".
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { parseBvh, forwardKinematics, clipFraming } from '../bvh.js';

const BASE = process.env.BASE_URL;
if (!BASE) {
  console.error('BASE_URL is not set');
  process.exit(2);
}
const SCREENSHOT = process.env.SCREENSHOT || '';
const TOKEN = process.env.MOTIONSMITH_API_TOKEN || '';
const TIMEOUT_MS = 30000;

const results = [];
class Skip extends Error {}

async function check(name, fn) {
  const t0 = Date.now();
  try {
    await fn();
    results.push({ name, status: 'passed' });
    console.log(`ok      ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    if (e instanceof Skip) {
      results.push({ name, status: 'skipped' });
      console.log(`skip    ${name}: ${e.message}`);
    } else {
      results.push({ name, status: 'failed' });
      console.log(`FAILED  ${name}: ${e && e.stack ? e.stack : e}`);
    }
  }
}

function assert(cond, msg) {
  if (!cond) throw new Error(msg);
}

// A small walker made here, so the upload check needs no endpoint: hips
// advancing along +Z, legs and arms swinging with a period of 30 frames.
function makeWalkerBvh(frames = 90) {
  const leg = (side, x) => `\tJOINT ${side}UpLeg\n\t{\n\t\tOFFSET ${x} -8 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\tJOINT ${side}Leg\n\t\t{\n\t\t\tOFFSET 0 -42 0\n\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\t\tJOINT ${side}Foot\n\t\t\t{\n\t\t\t\tOFFSET 0 -42 0\n\t\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\t\t\tEnd Site\n\t\t\t\t{\n\t\t\t\t\tOFFSET 0 -4 14\n\t\t\t\t}\n\t\t\t}\n\t\t}\n\t}\n`;
  const arm = (side, x) => `\t\tJOINT ${side}Arm\n\t\t{\n\t\t\tOFFSET ${x} 22 0\n\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\t\tJOINT ${side}ForeArm\n\t\t\t{\n\t\t\t\tOFFSET 0 -28 0\n\t\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\t\t\tEnd Site\n\t\t\t\t{\n\t\t\t\t\tOFFSET 0 -26 0\n\t\t\t\t}\n\t\t\t}\n\t\t}\n`;
  const head = `HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n` +
    `\tJOINT Spine\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\tJOINT Head\n\t\t{\n\t\t\tOFFSET 0 40 0\n\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n` +
    `\t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 0 18 0\n\t\t\t}\n\t\t}\n` +
    arm('Left', 17) + arm('Right', -17) + `\t}\n` + leg('Left', 9) + leg('Right', -9) + `}\n`;
  const rows = [];
  for (let f = 0; f < frames; f++) {
    const ph = (2 * Math.PI * f) / 30;
    const s = Math.sin(ph);
    const swing = 28 * s;
    const knee = (p) => 30 * Math.max(0, Math.sin(p));
    const v = [0, 92 + 2 * Math.cos(2 * ph), 4 * f, 0, 0, 0];
    v.push(0, 3, 0, 0, -3 * s, 0); // spine, head
    v.push(0, -swing, 0, 0, -12, 0); // left arm, forearm
    v.push(0, swing, 0, 0, -12, 0); // right arm, forearm
    v.push(0, swing, 0, 0, knee(ph), 0, 0, 0, 0); // left leg
    v.push(0, -swing, 0, 0, knee(ph + Math.PI), 0, 0, 0, 0); // right leg
    rows.push(v.map((x) => x.toFixed(4)).join(' '));
  }
  return `${head}MOTION\nFrames: ${frames}\nFrame Time: 0.0333333\n${rows.join('\n')}\n`;
}

async function serverFetch(p, init = {}) {
  const headers = { ...(init.headers || {}) };
  if (TOKEN && p.startsWith('/v1/')) headers.Authorization = `Bearer ${TOKEN}`;
  return fetch(new URL(p, BASE), { ...init, headers });
}

async function offered() {
  try {
    const res = await serverFetch('/openapi.json');
    if (!res.ok) return null;
    const doc = await res.json();
    const set = new Set();
    for (const [p, ops] of Object.entries(doc.paths || {})) for (const m of Object.keys(ops)) set.add(`${m} ${p}`);
    return set;
  } catch {
    return null;
  }
}

function need(endpoints, ...keys) {
  const missing = keys.filter((k) => endpoints && !endpoints.has(k));
  if (missing.length) throw new Skip(`the server does not offer ${missing.map((k) => k.replace(/^\w+/, (m) => m.toUpperCase())).join(', ')} yet`);
}

// Hash and ink count of the canvas, read in the page.
async function canvasState(page) {
  return page.evaluate(() => {
    const c = document.getElementById('view');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let h = 2166136261;
    let ink = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] > 0 && d[i] + d[i + 1] + d[i + 2] < 600) ink += 1;
      h = Math.imul(h ^ (d[i] | (d[i + 1] << 8) | (d[i + 2] << 16) | (d[i + 3] << 24)), 16777619) >>> 0;
    }
    return { hash: h, ink };
  });
}

// The lowest point of a clip's drawn body over all its frames (file units),
// from the BVH text itself rather than from what the page says.
function lowestBodyPoint(text) {
  const clip = parseBvh(text);
  const { body } = clipFraming(clip);
  let lo = Infinity;
  for (let f = 0; f < clip.frames; f++) {
    const pose = forwardKinematics(clip, f);
    pose.joints.forEach((p, i) => {
      if (body[i]) lo = Math.min(lo, p[1]);
    });
    for (const e of pose.ends) if (e) lo = Math.min(lo, e[1]);
  }
  return lo;
}

// What the scene canvas says about its walkers.
async function sceneState(page) {
  return page.evaluate(() => {
    const d = document.getElementById('scene').dataset;
    const list = (s) => (s ? s.split(',') : []);
    return {
      walkers: Number(d.walkers),
      frames: list(d.frames).map(Number),
      positions: list(d.positions).map(Number),
      floor: d.floor === '' ? NaN : Number(d.floor),
      lowest: list(d.lowest).map(Number),
      clips: list(d.clips),
      cycles: list(d.cycles).map(Number),
      waveWalker: d.waveWalker,
      answers: window.motionsmithPreview.scene.answers,
      texts: window.motionsmithPreview.scene.walkers.map((w) => w.text),
    };
  });
}

const clipCount = (page) => page.locator('#clips li').count();

async function waitIdle(page) {
  await page.waitForFunction(() => document.body.dataset.busy === '0', null, { timeout: TIMEOUT_MS });
}

async function errorText(page) {
  return (await page.locator('#error').isVisible()) ? page.locator('#error').innerText() : '';
}

async function main() {
  const endpoints = await offered();
  console.log(`server: ${BASE}; documented operations: ${endpoints ? [...endpoints].filter((k) => k.includes('/v1/')).join(', ') : 'unknown'}`);
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'motionsmith-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1280, height: 940 },
    acceptDownloads: true,
  });
  const page = context.pages()[0] || (await context.newPage());
  page.setDefaultTimeout(TIMEOUT_MS);
  const pageErrors = [];
  const foreign = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => {
    // Failed requests (404 of a missing endpoint, 422 on purpose) are checked where they happen.
    if (m.type() === 'error' && !/Failed to load resource/.test(m.text())) pageErrors.push(m.text());
  });
  page.on('request', (r) => {
    if (!r.url().startsWith(BASE) && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) foreign.push(r.url());
  });

  try {
    await check('the page loads with its scripts and asks nothing of other hosts', async () => {
      const res = await page.goto(new URL('/', BASE).href);
      assert(res && res.ok(), `GET / answered ${res && res.status()}`);
      await page.waitForFunction(() => document.body.dataset.ready === 'true' && document.body.dataset.endpoints);
      assert((await page.title()).includes('motionsmith'), 'title');
      if (TOKEN) await page.fill('#token', TOKEN);
      assert(pageErrors.length === 0, `page errors: ${pageErrors.join('; ')}`);
      assert(foreign.length === 0, `requests to other hosts: ${foreign.join(', ')}`);
    });

    await check('buttons follow what the server offers', async () => {
      // Missing endpoints disable their button with a reason; offered ones stay usable.
      for (const [id, key] of [['synth-add', 'get /v1/synth'], ['train', 'post /v1/analyze']]) {
        const button = page.locator(`#${id}`);
        const offeredHere = !endpoints || endpoints.has(key);
        assert((await button.isEnabled()) === offeredHere, `#${id} enabled=${!offeredHere} but ${key} offered=${offeredHere}`);
        if (!offeredHere) assert(/not available on this server/.test(await button.getAttribute('title')), `#${id} gives no reason`);
      }
    });

    const walker = makeWalkerBvh(90);
    await check('a clip uploads and the page reads it as the server does', async () => {
      await page.setInputFiles('#file', { name: 'walker.bvh', mimeType: 'text/plain', buffer: Buffer.from(walker) });
      await page.waitForFunction(() => document.querySelectorAll('#clips li').length === 1);
      const info = await page.locator('#clip-info').innerText();
      const res = await serverFetch('/v1/inspect', { method: 'POST', headers: { 'Content-Type': 'text/plain' }, body: walker });
      if (res.status === 404) throw new Skip('POST /v1/inspect is not offered, page side checked only');
      assert(res.ok, `inspect answered ${res.status}`);
      const s = await res.json();
      const expected = `walker: ${s.joints.length} joints, ${s.channel_count} channels, ${s.frames} frames`;
      assert(info.startsWith(expected), `clip info "${info}", server says "${expected}"`);
    });

    await check('the skeleton draws and moves between animation frames', async () => {
      const a = await canvasState(page);
      await page.waitForTimeout(400);
      const b = await canvasState(page);
      assert(a.ink > 400, `only ${a.ink} dark pixels on the canvas`);
      assert(a.hash !== b.hash, 'the canvas did not change while playing');
      // Pausing freezes the picture; the frame slider moves it.
      await page.click('#play');
      await page.waitForTimeout(100);
      const c = await canvasState(page);
      await page.waitForTimeout(300);
      const d = await canvasState(page);
      assert(c.hash === d.hash, 'the canvas changed while paused');
      await page.locator('#frame').fill('45');
      await page.waitForTimeout(100);
      const e = await canvasState(page);
      assert(e.hash !== d.hash, 'moving the frame slider did not redraw');
      assert((await page.locator('#frame-label').innerText()).startsWith('45 /'), 'frame label');
      await page.click('#play');
    });

    await check('the shown clip downloads as the BVH it holds', async () => {
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
      const file = await download.path();
      assert(fs.readFileSync(file, 'utf8') === walker, 'downloaded text differs from the uploaded clip');
      assert(download.suggestedFilename() === 'walker.bvh', download.suggestedFilename());
    });

    await check('the shown clip downloads as the GLB the service writes of it', async () => {
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-glb')]);
      const got = fs.readFileSync(await download.path());
      assert(download.suggestedFilename() === 'walker.glb', download.suggestedFilename());
      assert(got.subarray(0, 4).toString('latin1') === 'glTF', 'no GLB magic');
      const headers = { 'Content-Type': 'text/plain' };
      if (TOKEN) headers.Authorization = `Bearer ${TOKEN}`;
      const res = await fetch(`${BASE}/v1/inspect?format=glb&unit_scale=0.01`, { method: 'POST', headers, body: walker });
      assert(res.ok, `inspect answered ${res.status}`);
      assert(Buffer.from(await res.arrayBuffer()).equals(got), 'the download differs from the service answer');
    });

    const PERIOD = 36;
    await check('a synthetic walk can be picked', async () => {
      need(endpoints, 'get /v1/synth');
      await page.selectOption('#synth-skeleton', 'bandai');
      await page.selectOption('#synth-motion', 'walk');
      await page.fill('#synth-period', String(PERIOD));
      await page.fill('#synth-frames', '180');
      await page.fill('#synth-leadin', '20');
      await page.fill('#synth-seed', '11');
      const before = await clipCount(page);
      await page.click('#synth-add');
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      assert((await clipCount(page)) === before + 1, 'no clip was added');
      const info = await page.locator('#clip-info').innerText();
      assert(/22 joints, 132 channels, 180 frames/.test(info), info);
    });

    await check('contacts are marked on the floor and the slide is shown', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/evaluate');
      await page.locator('#clips li .name', { hasText: /^synth-walk-bandai-s11 \(/ }).click();
      await page.waitForFunction(() => /slide [0-9.]+ per contact frame/.test(document.getElementById('ground-info').textContent));
      const info = await page.locator('#ground-info').innerText();
      // The page shows the server's own measure of the clip.
      const shown = await page.evaluate(() => window.motionsmithPreview.state.clips.find((c) => c.id === window.motionsmithPreview.state.shownId).text);
      const res = await serverFetch('/v1/evaluate', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ bvh: shown }) });
      const m = (await res.json()).ground.contacts.measures;
      const slide = Number(/slide ([0-9.]+) per contact frame/.exec(info)[1]);
      assert(Math.abs(slide - m.slide_per_contact_frame) < 1e-3, `page shows slide ${slide}, server ${m.slide_per_contact_frame}`);
      // Over one stride some frame has a foot touching the floor, marked.
      await page.click('#play');
      const prints = Number(await page.locator('#view').getAttribute('data-footprints'));
      assert(prints >= 4, `only ${prints} footprints drawn`);
      let touching = 0;
      for (let f = 20; f < 20 + PERIOD && touching === 0; f += 3) {
        await page.locator('#frame').fill(String(f));
        await page.waitForTimeout(50);
        touching = Number(await page.locator('#view').getAttribute('data-touching'));
      }
      assert(touching > 0, 'no contact marked over a whole stride');
      await page.click('#play');
    });

    await check('extract cycle finds the synthetic period and shows the report', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/extract-cycle');
      await page.locator('#clips li .name', { hasText: /^synth-walk-bandai-s11 \(/ }).click();
      await page.click('#extract');
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      const report = await page.locator('#report').innerText();
      const m = /period (\d+) frames/.exec(report);
      assert(m && Number(m[1]) === PERIOD, `report: ${report.slice(0, 300)}`);
      const info = await page.locator('#clip-info').innerText();
      assert(info.includes(`${PERIOD} frames`), info);
    });

    await check('loop repeats the cycle and reports both methods', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/loop');
      await page.locator('#clips li .name', { hasText: /^synth-walk-bandai-s11 \(/ }).click();
      await page.fill('#loop-cycles', '3');
      await page.check('#loop-extract');
      await page.click('#loop');
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      const report = await page.locator('#report').innerText();
      // Both of the paper's methods are scored, and the pick is one of the scored methods.
      const picked = /^method: (\w+)/m.exec(report);
      assert(picked && new RegExp(`^  ${picked[1]}\\s+C = `, 'm').test(report), report.slice(0, 400));
      assert(/lagrange\s+C = /.test(report) && /spline\s+C = /.test(report), report.slice(0, 400));
      const info = await page.locator('#clip-info').innerText();
      assert(info.includes(`${3 * PERIOD} frames`), info);
    });

    await check('connect joins two clips', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/connect');
      await page.locator('#clips li .name', { hasText: /^synth-walk-bandai-s11 \(/ }).click();
      await page.fill('#synth-seed', '12');
      await page.click('#synth-add');
      await waitIdle(page);
      await page.locator('#clips li .name', { hasText: /^synth-walk-bandai-s11 \(/ }).click();
      await page.selectOption('#connect-second', { label: 'synth-walk-bandai-s12' });
      await page.click('#connect');
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      const report = await page.locator('#report').innerText();
      assert(/m = \d+ correction frames, seam at frame \d+/.test(report), report.slice(0, 400));
      const frames = Number(/(\d+) frames at/.exec(await page.locator('#clip-info').innerText())[1]);
      assert(frames > 180 && frames <= 360, `connected clip has ${frames} frames`);
    });

    await check('an API error shows its problem title and detail', async () => {
      need(endpoints, 'get /v1/synth');
      const shows = async (doc, status) => {
        const err = await errorText(page);
        assert(doc.title && doc.detail, `not a problem document: ${JSON.stringify(doc)}`);
        assert(err.startsWith(`${status} ${doc.title}`) && err.includes(doc.detail), `error box "${err}", problem ${JSON.stringify(doc)}`);
      };
      // Too many frames for the synthetic walker: a 4xx from the server.
      await page.fill('#synth-frames', '999999999');
      await page.click('#synth-add');
      await waitIdle(page);
      const res = await serverFetch('/v1/synth?frames=999999999');
      assert(res.status >= 400 && res.status < 500, `server answered ${res.status}`);
      await shows(await res.json(), res.status);
      await page.fill('#synth-frames', '180');
      if (endpoints && !endpoints.has('post /v1/extract-cycle')) return;
      // A clip that stands still has no cycle: the server answers 422.
      const still = makeWalkerBvh(60).replace(/MOTION[\s\S]*$/, () => {
        const row = new Array(6 + 3 * 12).fill('0').join(' ');
        return `MOTION\nFrames: 60\nFrame Time: 0.0333333\n${new Array(60).fill(row).join('\n')}\n`;
      });
      await page.setInputFiles('#file', { name: 'still.bvh', mimeType: 'text/plain', buffer: Buffer.from(still) });
      await page.locator('#clips li .name', { hasText: /^still / }).click();
      await page.click('#extract');
      await waitIdle(page);
      const r2 = await serverFetch('/v1/extract-cycle', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ bvh: still }) });
      assert(r2.status === 422, `server answered ${r2.status} for a clip with no cycle`);
      await shows(await r2.json(), r2.status);
    });

    await check('a feature slider changes the emphasized walk, and back at zero it is the same again', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/analyze', 'post /v1/emphasize');
      // Untick everything so far, then add six labelled synthetic walks.
      for (const box of await page.locator('#clips li input[type="checkbox"]').all()) await box.uncheck();
      // The groups differ by a planted style: smaller or larger swings.
      const groups = [['female', 0.8], ['male', 1.25]];
      for (const [label, amplitude] of groups) {
        for (let k = 0; k < 3; k++) {
          await page.fill('#synth-period', '36');
          await page.fill('#synth-amplitude', String(amplitude));
          await page.fill('#synth-noise', '0.5'); // each walk its own, beside the planted style
          await page.fill('#synth-frames', '160');
          await page.fill('#synth-leadin', '0');
          await page.fill('#synth-seed', String(100 + k + (label === 'male' ? 10 : 0)));
          await page.fill('#synth-labels', `gender=${label}`);
          await page.click('#synth-add');
          await waitIdle(page);
        }
      }
      let err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      await page.fill('#emph-cycles', '2');
      const answers = () => page.evaluate(() => window.motionsmithPreview.emphasizeAnswers);
      const before = await answers();
      await page.click('#train');
      await page.waitForFunction((n) => window.motionsmithPreview.emphasizeAnswers > n || !document.getElementById('error').hidden, before);
      err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      const report = await page.locator('#report').innerText();
      assert(/scores before/.test(report), report.slice(0, 300));
      const slider = page.locator('#sliders input[data-key="feature:gender"]');
      assert((await slider.count()) === 1, 'no gender slider');
      const base = await page.evaluate(() => window.motionsmithPreview.lastEmphasizeBvh);
      const move = async (v) => {
        const n = await answers();
        await slider.fill(String(v));
        // Wait for the answer to this slider position (not an earlier request still on its way).
        await page.waitForFunction(([k, amount]) => {
          const p = window.motionsmithPreview;
          const sent = p.lastEmphasizeRequest && p.lastEmphasizeRequest.features.find((f) => f.attribute === 'gender');
          return (p.emphasizeAnswers > k && (sent ? sent.amount : 0) === amount) || !document.getElementById('error').hidden;
        }, [n, v]);
        await waitIdle(page);
        const e = await errorText(page);
        assert(!e, `error shown: ${e}`);
        return page.evaluate(() => window.motionsmithPreview.lastEmphasizeBvh);
      };
      const moved = await move(2.5);
      assert(moved !== base, 'the slider did not change the returned BVH');
      const back = await move(0);
      assert(back === base, 'back at zero the BVH differs from the first answer');
      const again = await move(1.5);
      assert(again !== base && again !== moved, 'a smaller amount gave the same walk');
      const a = await canvasState(page);
      await page.waitForTimeout(300);
      const b = await canvasState(page);
      assert(a.hash !== b.hash && a.ink > 400, 'the emphasized walk does not play');
    });

    await check('the trained model shows its plots as images', async () => {
      need(endpoints, 'post /v1/analyze', 'get /v1/models/{id}/plots/scree.svg');
      const kinds = ['scree', 'scores', 'importance', 'group-means'].filter((k) => endpoints.has(`get /v1/models/{id}/plots/${k}.svg`));
      await page.waitForFunction((n) => {
        const imgs = [...document.querySelectorAll('#plots img')];
        return imgs.length === n && imgs.every((i) => i.complete && i.naturalWidth > 0);
      }, kinds.length);
      const shown = await page.$$eval('#plots img', (imgs) => imgs.map((i) => i.dataset.kind));
      assert(JSON.stringify(shown) === JSON.stringify(kinds), `plots shown: ${shown}, offered: ${kinds}`);
      assert(await page.locator('#plots-box').isVisible(), 'the plots box is hidden');
    });

    const FLOOR_TOLERANCE = 1; // file units (cm): well under the 3 cm a touching foot may float
    await check('the scene draws N walkers from variations after the slider is set', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/analyze', 'post /v1/variations');
      await page.click('#mode-scene');
      await page.waitForFunction(() => window.motionsmithPreview.scene.answers > 0 || !document.getElementById('error').hidden);
      await waitIdle(page);
      // The demo model: trained here from eight synthetic walks of 30 to 36 frame cycles.
      const answers = await page.evaluate(() => window.motionsmithPreview.scene.answers);
      await page.selectOption('#scene-model', 'demo');
      await page.locator('#scene-count').fill('7');
      await page.waitForFunction((n) => {
        const s = window.motionsmithPreview.scene;
        return (s.answers > n && s.lastRequest && s.lastRequest.count === 7) || !document.getElementById('error').hidden;
      }, answers);
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      await page.waitForTimeout(100);
      const s = await sceneState(page);
      assert(s.walkers === 7 && s.clips.length === 7 && new Set(s.clips).size === 7, `walkers drawn: ${s.walkers}, clips ${s.clips}`);
      assert(await page.locator('#scene').isVisible(), 'the scene canvas is hidden');
      assert(!(await page.locator('#view').isVisible()), 'the clip canvas still shows');
      // Individuals differ in cycle length (the demo's walks do).
      assert(new Set(s.cycles).size > 1, `every walker has the same cycle: ${s.cycles}`);
      const ink = await page.evaluate(() => {
        const c = document.getElementById('scene');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && d[i] + d[i + 1] + d[i + 2] < 450) n += 1;
        return n;
      });
      assert(ink > 7 * 60, `only ${ink} dark pixels for 7 walkers`);
    });

    await check('the walkers move, each at its own pace', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/analyze', 'post /v1/variations');
      const a = await sceneState(page);
      await page.waitForTimeout(500);
      const b = await sceneState(page);
      assert(a.walkers === b.walkers && a.walkers > 0, 'no walkers');
      for (let i = 0; i < a.walkers; i++) {
        assert(a.frames[i] !== b.frames[i], `walker ${i} stayed on frame ${a.frames[i]}`);
        assert(a.positions[i] !== b.positions[i], `walker ${i} stayed at ${a.positions[i]}`);
      }
      const steps = a.positions.map((p, i) => b.positions[i] - p);
      console.log(`        path positions moved by ${steps.map((x) => x.toFixed(1)).join(', ')} in 0.5 s`);
    });

    const onOneFloor = async () => {
      const s = await sceneState(page);
      assert(Number.isFinite(s.floor), `no floor: ${s.floor}`);
      const lows = s.texts.map(lowestBodyPoint);
      const worst = Math.max(...lows.map((l) => Math.abs(l - s.floor)));
      console.log(`        floor ${s.floor.toFixed(3)}; lowest feet ${lows.map((l) => l.toFixed(3)).join(', ')}`);
      assert(worst <= FLOOR_TOLERANCE, `a walker's feet are ${worst} from the floor at ${s.floor}`);
      return s;
    };
    await check('all walkers stand on one floor', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/analyze', 'post /v1/variations');
      await onOneFloor();
    });

    await check('the conditioning controls re-request the walkers', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/analyze', 'post /v1/variations');
      const answers = await page.evaluate(() => window.motionsmithPreview.scene.answers);
      await page.selectOption('#scene-attribute', 'stride');
      await page.selectOption('#scene-toward', 'big');
      await page.locator('#scene-spread').fill('0');
      await page.locator('#scene-amount').fill('2');
      await page.waitForFunction((n) => {
        const s = window.motionsmithPreview.scene;
        const f = s.lastRequest && s.lastRequest.features[0];
        return (s.answers > n && f && f.amount === 2 && f.spread === 0) || !document.getElementById('error').hidden;
      }, answers);
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      const values = await page.evaluate(() => window.motionsmithPreview.scene.walkers.map((w) => w.report.features.stride.value));
      assert(values.length === 7 && values.every((v) => Math.abs(v - 2) < 0.25), `stride values ${values}`);
    });

    await check('the wave button connects the chosen walker to a wave and swaps its clip', async () => {
      need(endpoints, 'get /v1/synth', 'post /v1/analyze', 'post /v1/variations', 'post /v1/connect');
      const before = await sceneState(page);
      const chosen = 2;
      await page.selectOption('#scene-walker', String(chosen));
      await page.click('#scene-wave');
      await page.waitForFunction(() => document.getElementById('scene').dataset.waveWalker !== '' || !document.getElementById('error').hidden);
      await waitIdle(page);
      const err = await errorText(page);
      assert(!err, `error shown: ${err}`);
      await page.waitForTimeout(100);
      const after = await sceneState(page);
      assert(after.waveWalker === String(chosen), `wave walker ${after.waveWalker}`);
      const frames = (c) => Number(c.split(':')[1]);
      assert(after.clips[chosen] !== before.clips[chosen], 'the chosen walker kept its clip');
      assert(frames(after.clips[chosen]) > frames(before.clips[chosen]), `frames ${before.clips[chosen]} -> ${after.clips[chosen]}`);
      for (let i = 0; i < before.clips.length; i++) {
        if (i !== chosen) assert(after.clips[i] === before.clips[i], `walker ${i} changed too`);
      }
      // The connected clip is the walker's walk followed by the wave: longer by more than half the wave.
      const wave = await (await serverFetch('/v1/synth?motion=wave-right-hand&skeleton=bandai')).text();
      assert(frames(after.clips[chosen]) >= frames(before.clips[chosen]) + parseBvh(wave).frames / 2, `frames ${after.clips[chosen]}`);
      assert(/^connect\nmethod: \w+, m = \d+/.test(await page.locator('#report').innerText()), 'no connect report');
      await onOneFloor();
    });

    if (SCREENSHOT) {
      await page.evaluate(() => window.scrollTo(0, 0));
      await page.waitForTimeout(300);
      const sceneShot = SCREENSHOT.replace(/\.png$/, '-scene.png');
      await page.locator('.viewer').screenshot({ path: sceneShot });
      console.log(`screenshot: ${sceneShot}`);
    }
    // Back to the single clip for the page's screenshot.
    await page.click('#mode-clip');

    if (SCREENSHOT) {
      // Fold the synthetic-clip form so the picture shows clips, sliders and the walk.
      await page.evaluate(() => {
        document.getElementById('synth-box').open = false;
        window.scrollTo(0, 0);
      });
      await page.waitForTimeout(700); // mid-walk, not the first frame
      await page.screenshot({ path: SCREENSHOT, fullPage: true });
      console.log(`screenshot: ${SCREENSHOT}`);
    }
    await check('no script errors happened on the page', async () => {
      assert(pageErrors.length === 0, pageErrors.join('; '));
      assert(foreign.length === 0, `requests to other hosts: ${foreign.join(', ')}`);
    });
  } finally {
    await context.close();
    fs.rmSync(userDataDir, { recursive: true, force: true });
  }
  const count = (s) => results.filter((r) => r.status === s).length;
  console.log(`${count('passed')} passed, ${count('failed')} failed, ${count('skipped')} skipped`);
  process.exit(count('failed') ? 1 : 0);
}

main().catch((e) => {
  console.error(e);
  console.log(`${results.filter((r) => r.status === 'passed').length} passed, ${results.filter((r) => r.status === 'failed').length + 1} failed`);
  process.exit(1);
});
