#!/usr/bin/env node
// Converts the Stanford bunny of the npm package `bunny` (1.0.1) into tec's data/bunny.ply.
//
//   node tools/convert_bunny/convert.js <path to the package's index.js> <output .ply>
//
// What it does, in order:
//  1. Reads `exports.positions=[[x,y,z],...]` and `exports.cells=[[i,j,k],...]` from the
//     package's index.js as JSON (the file is not executed).
//  2. Checks the data: 1839 vertices, 3674 triangles, every index in range, no degenerate
//     triangle.
//  3. Rotates y-up (the package's frame: the bunny's base is at y = min) to z-up, the frame a
//     robot sees it in when it sits on a table: (x, y, z) -> (x, -z, y), a proper rotation
//     (+90 degrees about x), so the outward counter-clockwise winding is kept.
//  4. Scales uniformly so the height (extent along the new z) is 0.155 m, the real bunny's
//     height, and translates so the bounding-box minimum is the origin.
//  5. Writes an ascii PLY: float x y z per vertex (each value printed with the fewest digits
//     that read back to the same float32), `list uchar int vertex_indices` per face.
// Only node's standard library is used. The output is deterministic (byte-identical on re-runs).
'use strict';
const fs = require('fs');

function die(message) {
  process.stderr.write(`convert.js: ${message}\n`);
  process.exit(1);
}

if (process.argv.length !== 4)
  die('usage: node convert.js <bunny package index.js> <output .ply>');
const [inputPath, outputPath] = process.argv.slice(2);

let text;
try {
  text = fs.readFileSync(inputPath, 'utf8');
} catch (e) {
  die(`cannot read ${inputPath}: ${e.message}`);
}

function readArray(name) {
  const match = new RegExp(`exports\\.${name}\\s*=\\s*\\[`).exec(text);
  if (!match) die(`${inputPath}: no 'exports.${name}=[...]' found`);
  // The array runs from its '[' to the matching ']' (the data holds no strings).
  const start = match.index + match[0].length - 1;
  let depth = 0, end = start;
  for (; end < text.length; ++end) {
    if (text[end] === '[') ++depth;
    else if (text[end] === ']' && --depth === 0) break;
  }
  if (depth !== 0) die(`${inputPath}: exports.${name} has no closing ']'`);
  try {
    return JSON.parse(text.slice(start, end + 1));
  } catch (e) {
    die(`${inputPath}: exports.${name} is not a JSON array: ${e.message}`);
  }
}

const positions = readArray('positions');
const cells = readArray('cells');
const EXPECTED_VERTICES = 1839, EXPECTED_FACES = 3674;
if (positions.length !== EXPECTED_VERTICES || cells.length !== EXPECTED_FACES)
  die(`${inputPath}: expected ${EXPECTED_VERTICES} positions and ${EXPECTED_FACES} cells, ` +
      `got ${positions.length} and ${cells.length} (not bunny 1.0.1?)`);
positions.forEach((p, i) => {
  if (!Array.isArray(p) || p.length !== 3 || !p.every(Number.isFinite))
    die(`${inputPath}: position ${i} is not three finite numbers`);
});
cells.forEach((c, f) => {
  if (!Array.isArray(c) || c.length !== 3 || !c.every(i => Number.isInteger(i) && i >= 0 && i < positions.length))
    die(`${inputPath}: cell ${f} is not three vertex indices in [0, ${positions.length})`);
  if (c[0] === c[1] || c[1] === c[2] || c[0] === c[2]) die(`${inputPath}: cell ${f} is degenerate`);
});

// y-up -> z-up: +90 degrees about x.
const rotated = positions.map(([x, y, z]) => [x, -z, y]);
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const p of rotated)
  for (let k = 0; k < 3; ++k) {
    lo[k] = Math.min(lo[k], p[k]);
    hi[k] = Math.max(hi[k], p[k]);
  }
const HEIGHT = 0.155;  // metres
const scale = HEIGHT / (hi[2] - lo[2]);
const metres = rotated.map(p => p.map((v, k) => Math.fround((v - lo[k]) * scale)));

// Shortest decimal that reads back as the same float32.
function float32Text(f) {
  if (f === 0) return '0';
  for (let digits = 1; digits <= 9; ++digits) {
    const s = String(Number(f.toPrecision(digits)));
    if (Math.fround(Number(s)) === f) return s;
  }
  return String(f);
}

const lines = [
  'ply',
  'format ascii 1.0',
  'comment Stanford bunny (Stanford 3D Scanning Repository), from the npm package bunny 1.0.1',
  'comment converted by tools/convert_bunny/convert.js: z up, height 0.155 m, bbox min at origin, metres',
  `element vertex ${metres.length}`,
  'property float x',
  'property float y',
  'property float z',
  `element face ${cells.length}`,
  'property list uchar int vertex_indices',
  'end_header',
];
for (const p of metres) lines.push(p.map(float32Text).join(' '));
for (const c of cells) lines.push(`3 ${c[0]} ${c[1]} ${c[2]}`);
fs.writeFileSync(outputPath, lines.join('\n') + '\n');

const extent = [0, 1, 2].map(k => ((hi[k] - lo[k]) * scale).toFixed(4));
process.stdout.write(`wrote ${outputPath}: ${metres.length} vertices, ${cells.length} faces, ` +
                     `extent ${extent.join(' x ')} m (scale ${scale.toPrecision(6)} m per unit)\n`);
