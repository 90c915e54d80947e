// three.js plays the service's answers as the service computes them: for
// each case of CASES_DIR/cases.json (written by `cargo test --test gltf`
// with GLTF_CHECK_DIR), headless Chromium loads the GLB with GLTFLoader
// and the portable BVH with BVHLoader (three from node_modules, served
// from 127.0.0.1: nothing from the internet), plays each with an
// AnimationMixer and compares every joint's world position at five frames
// with the service's forward kinematics: at most 1e-4 m apart. The GLB's
// animation must last frames x frame time. The control: the lossless BVH
// of a skeleton with position channels on non-root joints (Bandai) must be
// misread by BVHLoader (more than 1 cm off), the one of a CMU skeleton
// read right, or this test could not tell the forms apart.
//
//   CASES_DIR=/tmp/x/threejs CHROMIUM=/usr/bin/chromium node threejs.test.mjs
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const casesDir = process.env.CASES_DIR;
if (!casesDir) {
  console.error('CASES_DIR is not set');
  process.exit(2);
}
const TOLERANCE_M = 1e-4;
const cases = JSON.parse(fs.readFileSync(path.join(casesDir, 'cases.json'), 'utf8'));

const roots = {
  '/three/': path.join(here, 'node_modules', 'three'),
  '/cases/': casesDir,
};
const types = { '.js': 'text/javascript', '.html': 'text/html', '.json': 'application/json' };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://localhost');
  let file = null;
  if (url.pathname === '/') file = path.join(here, 'threejs.html');
  for (const [prefix, dir] of Object.entries(roots)) {
    if (url.pathname.startsWith(prefix)) {
      const candidate = path.resolve(dir, '.' + decodeURIComponent(url.pathname.slice(prefix.length - 1)));
      if (candidate.startsWith(path.resolve(dir) + path.sep)) file = candidate;
    }
  }
  if (!file || !fs.existsSync(file)) {
    res.writeHead(404).end();
    return;
  }
  res.writeHead(200, { 'content-type': types[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
const base = `http://127.0.0.1:${server.address().port}`;

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox'],
});
let passed = 0;
let failed = 0;
const outside = [];
try {
  const page = await browser.newPage();
  await page.route('**/*', (route) => {
    if (route.request().url().startsWith(base)) return route.continue();
    outside.push(route.request().url());
    return route.abort();
  });
  page.on('pageerror', (e) => console.log(`page error: ${e.message}`));
  await page.goto(base);
  await page.waitForFunction(() => window.ready === true, null, { timeout: 30000 });
  for (const c of cases) {
    const joints = Object.keys(c.samples[0].positions).length;
    const result = await page.evaluate((one) => window.checkCase(one), c);
    const control = result.lossless;
    delete result.lossless;
    const misread = !(control.maxError <= 0.01);
    if (misread === c.lossless_misread) {
      passed += 1;
      console.log(`ok ${c.name} lossless BVH via BVHLoader ${misread ? 'misread as expected' : 'read right'}: max error ${control.maxError.toExponential(2)} m`);
    } else {
      failed += 1;
      console.log(`FAILED ${c.name} lossless BVH control: max error ${control.maxError} m, expected ${c.lossless_misread ? 'a misreading' : 'a match'}`);
    }
    for (const [loader, r] of Object.entries(result)) {
      const problems = [];
      if (!(r.maxError <= TOLERANCE_M)) problems.push(`max error ${r.maxError} m (${r.worst})`);
      if (r.missing.length) problems.push(`joints not found: ${r.missing.join(', ')}`);
      if (r.checked !== joints * c.samples.length) problems.push(`${r.checked} positions checked`);
      if (loader === 'glb' && Math.abs(r.duration - c.frames * c.frame_time) > 1e-5) {
        problems.push(`duration ${r.duration} s, clip ${c.frames * c.frame_time} s`);
      }
      const label = `${c.name} ${loader === 'glb' ? 'GLB via GLTFLoader' : 'portable BVH via BVHLoader'}`;
      if (problems.length) {
        failed += 1;
        console.log(`FAILED ${label}: ${problems.join('; ')}`);
      } else {
        passed += 1;
        console.log(`ok ${label}: ${joints} joints x ${c.samples.length} frames, max error ${r.maxError.toExponential(2)} m`);
      }
    }
  }
  if (outside.length) {
    failed += 1;
    console.log(`FAILED requests outside 127.0.0.1: ${outside.join(', ')}`);
  }
} finally {
  await browser.close();
  server.close();
}
console.log(`three.js: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 && passed > 0 ? 0 : 1);
