// Unit tests of the scene's geometry (web/scene.js) on hand-made clips.
import test from 'node:test';
import assert from 'node:assert/strict';
import { parseBvh } from '../bvh.js';
import { prepareWalker, loopFrame, wrapPath, sceneCamera } from '../scene.js';

// A root walking 2 units a frame along +X at height 10, a foot hanging 10
// below it whose End Site dips to `dip` on frame 1.
function walker(frames = 5, dip = 0) {
  const rows = [];
  for (let f = 0; f < frames; f++) rows.push(`${2 * f} 10 0 0 0 0 0 0 0`);
  const foot = dip === 0 ? '0 -10 0' : `0 ${-10 - dip} 0`;
  return `HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n` +
    ` JOINT Foot\n {\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET ${foot}\n  }\n }\n}\n` +
    `MOTION\nFrames: ${frames}\nFrame Time: 0.1\n${rows.join('\n')}\n`;
}

test('a walker walking along +X walks along the path, and a seamless loop adds its last step', () => {
  const w = prepareWalker(parseBvh(walker(5)));
  // Heading +X is turned onto +U: travel 8 over 4 steps, 10 for the loop of 5 frames.
  assert.ok(Math.abs(w.loopTravel - 10) < 1e-9, String(w.loopTravel));
  const open = prepareWalker(parseBvh(walker(5)), { seamless: false });
  assert.ok(Math.abs(open.loopTravel - 8) < 1e-9);
  const [u, side] = w.toPath([6, 10, 0]);
  assert.ok(Math.abs(u - 6) < 1e-9 && Math.abs(side) < 1e-9, `${u}, ${side}`);
});

test('the lowest foot point is the lowest body point over every frame', () => {
  assert.equal(prepareWalker(parseBvh(walker(5))).lowest, 0);
  assert.equal(prepareWalker(parseBvh(walker(5, 3))).lowest, -3);
});

test('frames follow the clock and count the passes', () => {
  const clip = parseBvh(walker(5));
  assert.deepEqual(loopFrame(clip, 0), { frame: 0, loops: 0 });
  assert.deepEqual(loopFrame(clip, 0.3), { frame: 3, loops: 0 });
  assert.deepEqual(loopFrame(clip, 1.2), { frame: 2, loops: 2 });
  assert.deepEqual(loopFrame(clip, -1), { frame: 0, loops: 0 });
});

test('the path wraps into [-L/2, L/2)', () => {
  assert.equal(wrapPath(0, 10), 0);
  assert.equal(wrapPath(6, 10), -4);
  assert.equal(wrapPath(-5, 10), -5);
  assert.equal(wrapPath(5, 10), -5);
  assert.equal(wrapPath(27, 10), -3);
});

test('the camera fits the floor box in the canvas and puts nearer lanes lower and nearer', () => {
  const box = { uMin: -100, uMax: 100, wMin: -50, wMax: 50, tall: 40 };
  const cam = sceneCamera(box, 800, 400);
  for (const u of [-100, 100]) {
    for (const w of [-50, 50]) {
      for (const y of [0, 40]) {
        const [x, v] = cam.project([u, y, w]);
        assert.ok(x >= -1e-9 && x <= 800 + 1e-9 && v >= -1e-9 && v <= 400 + 1e-9, `${u},${y},${w} -> ${x},${v}`);
      }
    }
  }
  assert.ok(cam.depth([0, 0, 50]) > cam.depth([0, 0, -50]));
  assert.ok(cam.project([0, 0, 50])[1] > cam.project([0, 0, -50])[1]);
  // Up is up on screen.
  assert.ok(cam.project([0, 40, 0])[1] < cam.project([0, 0, 0])[1]);
});
