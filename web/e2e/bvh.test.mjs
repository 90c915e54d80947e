// Unit tests of the page's BVH parser and forward kinematics (node's test runner).
import test from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { parseBvh, forwardKinematics, clipFraming, skeletonBones, bodyCentre, parseLabels, formatLabels } from '../bvh.js';

const close = (a, b, tol = 1e-9) => {
  assert.equal(a.length, b.length);
  a.forEach((x, i) => assert.ok(Math.abs(x - b[i]) <= tol, `component ${i}: ${x} vs ${b[i]} (${a} vs ${b})`));
};

// Root with 6 channels in the given rotation order, one child 3 channels, an End Site.
function chain(order, frames) {
  return [
    'HIERARCHY',
    'ROOT Hips',
    '{',
    '\tOFFSET 0 0 0',
    `\tCHANNELS 6 Xposition Yposition Zposition ${order.map((a) => `${a}rotation`).join(' ')}`,
    '\tJOINT Knee',
    '\t{',
    '\t\tOFFSET 0 1 0',
    '\t\tCHANNELS 3 Zrotation Xrotation Yrotation',
    '\t\tEnd Site',
    '\t\t{',
    '\t\t\tOFFSET 0 0 2',
    '\t\t}',
    '\t}',
    '}',
    'MOTION',
    `Frames: ${frames.length}`,
    'Frame Time: 0.0333333',
    ...frames.map((f) => f.join(' ')),
  ].join('\n');
}

test('a zero pose puts every joint at the sum of the offsets above it', () => {
  const clip = parseBvh(chain(['Z', 'X', 'Y'], [[5, 6, 7, 0, 0, 0, 0, 0, 0]]));
  const p = forwardKinematics(clip, 0);
  close(p.joints[0], [5, 6, 7]);
  close(p.joints[1], [5, 7, 7]);
  close(p.ends[1], [5, 7, 9]);
  assert.equal(p.ends[0], null);
});

test('a 90 degree turn about Z carries the child from +Y to -X', () => {
  const clip = parseBvh(chain(['Z', 'X', 'Y'], [[0, 0, 0, 90, 0, 0, 0, 0, 0]]));
  const p = forwardKinematics(clip, 0);
  close(p.joints[1], [-1, 0, 0]);
  // The end site (0, 0, 2) is along Z, which a Z turn leaves alone.
  close(p.ends[1], [-1, 0, 2]);
});

test('the rotation is the product of axis rotations in the channel order', () => {
  // Rz(90) Rx(90) takes +Y to +Z; Rx(90) Rz(90) takes +Y to -X... then Rx keeps -X.
  const zx = parseBvh(chain(['Z', 'X', 'Y'], [[0, 0, 0, 90, 90, 0, 0, 0, 0]]));
  close(forwardKinematics(zx, 0).joints[1], [0, 0, 1]);
  const xz = parseBvh(chain(['X', 'Z', 'Y'], [[0, 0, 0, 90, 90, 0, 0, 0, 0]]));
  close(forwardKinematics(xz, 0).joints[1], [-1, 0, 0]);
});

test('position channels on a non-root joint replace its OFFSET', () => {
  const text = [
    'HIERARCHY', 'ROOT A', '{', ' OFFSET 0 0 0', ' CHANNELS 3 Xposition Yposition Zposition',
    ' JOINT B', ' {', '  OFFSET 100 100 100', '  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
    '  End Site', '  {', '   OFFSET 1 0 0', '  }', ' }', '}',
    'MOTION', 'Frames: 1', 'Frame Time: 0.01', '1 2 3 0 4 0 0 0 90',
  ].join('\r\n');
  const p = forwardKinematics(parseBvh(text), 0);
  close(p.joints[1], [1, 6, 3]);
  // Yrotation 90 turns +X into -Z.
  close(p.ends[1], [1, 6, 2]);
});

test('CRLF, tabs, exponents and a missing final newline parse', () => {
  const text = chain(['Z', 'X', 'Y'], [[1.5e1, 0, 0, 0, 0, 0, 0, 0, 0], [-2.5E-1, 0, 0, 0, 0, 0, 0, 0, 0]]).replace(/\n/g, '\r\n');
  const clip = parseBvh(text);
  assert.equal(clip.frames, 2);
  assert.equal(clip.channelCount, 9);
  assert.equal(clip.values[0], 15);
  assert.equal(clip.values[9], -0.25);
  assert.equal(clip.frameTime, 0.0333333);
});

test('a frame line with the wrong number of values is an error naming its line', () => {
  const text = chain(['Z', 'X', 'Y'], [[0, 0, 0, 0, 0, 0, 0, 0, 0], [0, 0, 0]]);
  assert.throws(() => parseBvh(text), /line 20: 3 values, expected 9/);
});

test('Frames not matching the frame lines is an error', () => {
  const text = chain(['Z', 'X', 'Y'], [[0, 0, 0, 0, 0, 0, 0, 0, 0]]).replace('Frames: 1', 'Frames: 2');
  assert.throws(() => parseBvh(text), /Frames: 2 but 1 frame lines/);
});

test('framing finds the walking direction from the root travel', () => {
  // Root moves along +X by 10 per frame: heading is +90 degrees about Y.
  const frames = Array.from({ length: 30 }, (_, f) => [10 * f, 0, 0, 0, 0, 0, 0, 0, 0]);
  const framing = clipFraming(parseBvh(chain(['Z', 'X', 'Y'], frames)));
  assert.ok(Math.abs(framing.heading - Math.PI / 2) < 1e-9, `heading ${framing.heading}`);
  assert.equal(framing.ground, 0);
  assert.equal(framing.height, 1);
});

test('a joint moved by its own position channels hangs under its parent without a bone', () => {
  // Like the Bandai files: a root fixed at the origin, a Hips whose position
  // channels walk away, and a Spine whose position channels stay constant.
  const text = [
    'HIERARCHY', 'ROOT joint_Root', '{', ' OFFSET 0 0 0', ' CHANNELS 3 Xposition Yposition Zposition',
    ' JOINT Hips', ' {', '  OFFSET 0 90 0', '  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
    '  JOINT Spine', '  {', '   OFFSET 0 10 0', '   CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
    '   End Site', '   {', '    OFFSET 0 10 0', '   }', '  }', ' }', '}',
    'MOTION', 'Frames: 3', 'Frame Time: 0.5',
    '0 0 0 0 90 0 0 0 0 0 10 0 0 0 0',
    '0 0 0 0 90 50 0 0 0 0 10 0 0 0 0',
    '0 0 0 0 90 100 0 0 0 0 10 0 5 0 0',
  ].join('\n');
  const clip = parseBvh(text);
  const { bones, body } = skeletonBones(clip);
  assert.deepEqual(bones, [[1, 2]]);
  assert.deepEqual(body, [false, true, true]);
  const framing = clipFraming(clip);
  // The body walks along +Z, stands 20 units tall on y = 90.
  assert.ok(Math.abs(framing.heading) < 1e-9);
  assert.equal(framing.ground, 90);
  assert.ok(Math.abs(framing.height - 20) < 1e-9);
  close(bodyCentre(forwardKinematics(clip, 1), body), [0, 95, 50]);
});

test('labels parse from attribute=value lists and print back the same', () => {
  const labels = parseLabels('gender=female, age: old;energy = active');
  assert.deepEqual(labels, { gender: 'female', age: 'old', energy: 'active' });
  assert.equal(formatLabels(labels), 'gender=female, age=old, energy=active');
  assert.throws(() => parseLabels('gender'), /not attribute=value/);
});

test('real Bandai Namco walks stand upright and travel (MOTIONSMITH_DATA)', (t) => {
  const root = process.env.MOTIONSMITH_DATA;
  if (!root) {
    console.log('skipped: MOTIONSMITH_DATA not set');
    t.skip('MOTIONSMITH_DATA not set');
    return;
  }
  const dir = path.join(root, 'bandai-namco-2', 'walk');
  const files = fs.readdirSync(dir).filter((f) => f.endsWith('.bvh')).sort().slice(0, 10);
  assert.ok(files.length > 0);
  for (const f of files) {
    const clip = parseBvh(fs.readFileSync(path.join(dir, f), 'utf8'));
    assert.equal(clip.joints.length, 22, f);
    const framing = clipFraming(clip);
    // Adults in centimetres, from the lowest point to the head.
    assert.ok(framing.height > 120 && framing.height < 220, `${f}: height ${framing.height}`);
    const names = clip.joints.map((j) => j.name);
    const head = forwardKinematics(clip, 0).joints[names.indexOf('Head')];
    const foot = forwardKinematics(clip, 0).joints[names.indexOf('Foot_L')];
    assert.ok(head[1] - foot[1] > 100, `${f}: head ${head[1]} foot ${foot[1]}`);
    // The root joint stays at the origin and is not drawn; the body walks about 9 m.
    assert.ok(!framing.body[0], `${f}: joint_Root counted as body`);
    assert.equal(framing.bones.length, 20, f);
    const a = bodyCentre(forwardKinematics(clip, 0), framing.body);
    const b = bodyCentre(forwardKinematics(clip, clip.frames - 1), framing.body);
    const travel = Math.hypot(b[0] - a[0], b[2] - a[2]);
    assert.ok(travel > 500 && travel < 1500, `${f}: travel ${travel}`);
  }
});
