// Reads a PLY with three.js's PLYLoader, the reader the viewer uses, and
// compares its vertices with a text list of the expected points
// (`x y z r g b` per line, colours 0-255).
//   node web/tests/ply_reader.mjs cloud.ply expected.txt
// Exit 0 when they agree, 1 with a message when they do not.
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { PLYLoader } from 'three/examples/jsm/loaders/PLYLoader.js';

THREE.ColorManagement.enabled = false;  // colours as stored, r / 255

const [plyPath, expectedPath] = process.argv.slice(2);
const bytes = readFileSync(plyPath);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length);
const geometry = new PLYLoader().parse(buffer);
const expected = readFileSync(expectedPath, 'utf8').trim().split('\n')
  .map((line) => line.trim().split(/\s+/).map(Number));

const position = geometry.getAttribute('position');
const color = geometry.getAttribute('color');
const fail = (message) => {
  console.error(`${plyPath}: ${message}`);
  process.exit(1);
};
if (!position) fail('no position attribute');
if (!color) fail('no color attribute');
if (position.count !== expected.length) {
  fail(`${position.count} vertices, expected ${expected.length}`);
}
for (let i = 0; i < expected.length; ++i) {
  const [x, y, z, r, g, b] = expected[i];
  const got = [position.getX(i), position.getY(i), position.getZ(i)];
  [x, y, z].forEach((v, k) => {
    if (Math.abs(got[k] - v) > 1e-4 * Math.max(1, Math.abs(v))) {
      fail(`vertex ${i} coordinate ${k}: ${got[k]}, expected ${v}`);
    }
  });
  const rgb = [color.getX(i), color.getY(i), color.getZ(i)];
  [r, g, b].forEach((v, k) => {
    if (Math.abs(rgb[k] * 255 - v) > 1e-3) {
      fail(`vertex ${i} colour ${k}: ${rgb[k] * 255}, expected ${v}`);
    }
  });
}
console.log(`${plyPath}: ${expected.length} vertices agree`);
