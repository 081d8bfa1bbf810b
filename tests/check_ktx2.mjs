// Reads a .ktx2 that reliefdf wrote with ktx-parse, a KTX 2.0 reader not written here, and checks it
// against the float values it was written from.
//
// usage: node check_ktx2.mjs NODE_DIR FILE.ktx2 REFERENCE.f32 --bits 8|16|32 --grids a,b,... --width W
//        --height H --slices D [--surface] [--horizon S] [--rewrite OUT.ktx2]
//   NODE_DIR       where scripts/node_deps.sh installed the packages (BUILD_DIR/node)
//   REFERENCE.f32  little-endian float32s: every grid (W x H x D each, x fastest), then the surface
//                  samples (W x H) with --surface, then the horizon map (W x H x S) with --horizon
// Checks the header (vkFormat, typeSize, dimensions, one level, no supercompression), the Basic Data
// Format Descriptor, the key/value data (sorted keys, KTXorientation, KTXwriter, the JSON, the float32
// entries, bit for bit) and every texel: at or below its float value, and within one step of it (the
// largest value of the format at or below it: t / 255 x scale + offset for 8 bits, the half below for 16, the
// float itself for 32). With --rewrite, ktx-parse's writer then writes what it read to OUT.ktx2 (for
// reliefdf's reader to read back: another writer's layout). Exit 0 when all hold, 1 with the failures on stderr, 77 when ktx-parse is not
// installed in NODE_DIR.
import { createRequire } from "node:module";
import { readFileSync, writeFileSync } from "node:fs";
import { pathToFileURL } from "node:url";
import path from "node:path";

const [nodeDir, file, referenceFile, ...rest] = process.argv.slice(2);
const options = { surface: false, horizon: 0 };
for (let i = 0; i < rest.length; ++i) {
  const flag = rest[i];
  if (flag === "--surface") options.surface = true;
  else if (["--bits", "--width", "--height", "--slices", "--horizon"].includes(flag)) options[flag.slice(2)] = Number(rest[++i]);
  else if (flag === "--grids") options.grids = rest[++i].split(",");
  else if (flag === "--rewrite") options.rewrite = rest[++i];
  else {
    console.error(`unknown argument ${flag}`);
    process.exit(2);
  }
}

let ktx;
try {
  const resolved = createRequire(path.join(path.resolve(nodeDir), "package.json")).resolve("ktx-parse");
  ktx = await import(pathToFileURL(resolved).href);
} catch (e) {
  console.error(`ktx-parse is not installed in ${nodeDir} (scripts/node_deps.sh): ${e.message}`);
  process.exit(77);
}

const failures = [];
const expect = (condition, message) => {
  if (!condition) failures.push(message);
  return condition;
};
const equal = (actual, expected, what) =>
  expect(JSON.stringify(actual) === JSON.stringify(expected), `${what} is ${JSON.stringify(actual)}, expected ${JSON.stringify(expected)}`);

const bytes = new Uint8Array(readFileSync(file));
const container = ktx.read(bytes);
const { bits, width, height, slices, grids } = options;
const texelBytes = bits / 8;
const depth = grids.length * slices;
const voxels = width * height * slices;

// --- header and level ---
const vkFormat = { 8: ktx.VK_FORMAT_R8_UNORM, 16: ktx.VK_FORMAT_R16_SFLOAT, 32: ktx.VK_FORMAT_R32_SFLOAT }[bits];
equal(container.vkFormat, vkFormat, "vkFormat");
equal(container.typeSize, texelBytes, "typeSize");
equal([container.pixelWidth, container.pixelHeight, container.pixelDepth], [width, height, depth], "pixel size");
equal([container.layerCount, container.faceCount, container.levelCount], [0, 1, 1], "layers, faces, levels");
equal(container.supercompressionScheme, ktx.KHR_SUPERCOMPRESSION_NONE, "supercompressionScheme");
equal(container.levels.length, 1, "levels");
const level = container.levels[0];
equal(level.levelData.byteLength, voxels * grids.length * texelBytes, "level bytes");
equal(level.uncompressedByteLength, voxels * grids.length * texelBytes, "uncompressed level bytes");
expect((level.levelData.byteOffset - bytes.byteOffset) % 4 === 0, "the level does not start at a multiple of 4");

// --- the Basic Data Format Descriptor ---
equal(container.dataFormatDescriptor.length, 1, "descriptor blocks");
const dfd = container.dataFormatDescriptor[0];
equal([dfd.vendorId, dfd.descriptorType, dfd.versionNumber], [ktx.KHR_DF_VENDORID_KHRONOS, ktx.KHR_DF_KHR_DESCRIPTORTYPE_BASICFORMAT, 2], "DFD vendor, type, version");
equal([dfd.colorModel, dfd.colorPrimaries, dfd.transferFunction, dfd.flags],
      [ktx.KHR_DF_MODEL_RGBSDA, ktx.KHR_DF_PRIMARIES_BT709, ktx.KHR_DF_TRANSFER_LINEAR, ktx.KHR_DF_FLAG_ALPHA_STRAIGHT],
      "DFD model, primaries, transfer, flags");
equal(dfd.texelBlockDimension, [0, 0, 0, 0], "texelBlockDimension");
equal(dfd.bytesPlane, [texelBytes, 0, 0, 0, 0, 0, 0, 0], "bytesPlane");
if (equal(dfd.samples.length, 1, "samples")) {
  const sample = dfd.samples[0];
  const float = bits !== 8;
  const qualifiers = float ? ktx.KHR_DF_SAMPLE_DATATYPE_FLOAT | ktx.KHR_DF_SAMPLE_DATATYPE_SIGNED : 0;
  equal([sample.bitOffset, sample.bitLength, sample.channelType], [0, bits - 1, ktx.KHR_DF_CHANNEL_RGBSDA_RED | qualifiers], "sample offset, length, channel");
  equal(sample.samplePosition, [0, 0, 0, 0], "samplePosition");
  // SFLOAT: the floats -1 and 1 (signed samples read as Int32); UNORM: 0 and 255.
  const asInt32 = (f) => new Int32Array(new Float32Array([f]).buffer)[0];
  equal([sample.sampleLower, sample.sampleUpper], float ? [asInt32(-1), asInt32(1)] : [0, 255], "sampleLower, sampleUpper");
}

// --- key/value data ---
const keys = Object.keys(container.keyValue);
equal(keys, [...keys].sort(), "key order");
equal(container.keyValue.KTXorientation, "rdi", "KTXorientation");
expect(/^reliefdf \d+\.\d+\.\d+/.test(container.keyValue.KTXwriter ?? ""), `KTXwriter is ${container.keyValue.KTXwriter}`);
const text = new TextDecoder().decode(container.keyValue.reliefdf);
expect(text.endsWith("\0"), "the JSON entry is not NUL-terminated");
const meta = JSON.parse(text.replace(/\0$/, ""));
equal([meta.format_version, meta.width, meta.height, meta.slices], [2, width, height, slices], "JSON version and shape");
expect(meta.depth_texels > 0, `depth_texels ${meta.depth_texels}`);
expect(["repeat", "clamp"].includes(meta.wrap), `wrap ${meta.wrap}`);
equal(meta.grids.map((g) => g.name), grids, "grid names");
meta.grids.forEach((g, i) => {
  equal(g.first_slice, i * slices, `grids[${i}].first_slice`);
  expect(typeof g.safe === "boolean" && g.safe === (g.parameters.safe !== 0), `grids[${i}].safe is ${g.safe}`);
  expect(["trilinear", "nearest"].includes(g.lookup), `grids[${i}].lookup is ${g.lookup}`);
  expect(bits === 8 ? g.scale >= 0 && Math.fround(g.scale) === g.scale : g.scale === 1, `grids[${i}].scale is ${g.scale}`);
  expect(bits === 8 ? g.offset <= 0 && Math.fround(g.offset) === g.offset : g.offset === 0, `grids[${i}].offset is ${g.offset}`);
});

const reference = new Float32Array(new Uint8Array(readFileSync(referenceFile)).buffer);
let at = grids.length * voxels;
const floatEntry = (field, key, count) => {
  if (!expect(field !== undefined, `the JSON has no '${key}' field`)) return;
  equal([field.key, field.type, field.count], [key, "float32le", count], `the ${key} field`);
  const entry = container.keyValue[key];
  if (!expect(entry instanceof Uint8Array && entry.byteLength === 4 * count, `entry ${key} has ${entry?.byteLength} bytes, expected ${4 * count}`)) return;
  expect((entry.byteOffset - bytes.byteOffset) % 4 === 0, `entry ${key} does not start at a multiple of 4`);
  const values = new Float32Array(entry.slice().buffer);
  let differ = 0;
  for (let n = 0; n < count; ++n) differ += Object.is(values[n], reference[at + n]) ? 0 : 1;
  expect(differ === 0, `${differ} of the ${count} values of ${key} differ from the reference`);
  at += count;
};
if (options.surface) floatEntry(meta.surface, "reliefdf.surface.depths", width * height);
else expect(meta.surface === undefined && !("reliefdf.surface.depths" in container.keyValue), "a surface without --surface");
if (options.horizon) {
  floatEntry(meta.horizon, "reliefdf.horizon.values", width * height * options.horizon);
  equal(meta.horizon?.sectors, options.horizon, "horizon sectors");
}
equal(reference.length, at, "reference values");

// --- the texels: lower bounds within one step ---
const data = level.levelData.slice();  // a copy, aligned for the typed arrays
const half = (h) => {  // IEEE 754 binary16 bits to a number
  const sign = h & 0x8000 ? -1 : 1, exponent = (h >> 10) & 0x1f, fraction = h & 0x3ff;
  if (exponent === 0) return sign * fraction * 2 ** -24;
  if (exponent === 31) return fraction ? NaN : sign * Infinity;
  return sign * (1024 + fraction) * 2 ** (exponent - 25);
};
const u16 = new Uint16Array(data.buffer), f32 = new Float32Array(data.buffer);
meta.grids.forEach((g, i) => {
  let above = 0, loose = 0;
  for (let n = 0; n < voxels; ++n) {
    const index = i * voxels + n, value = reference[index];
    let stored, next;
    if (bits === 8) {
      // The decoder's float arithmetic: float(t) / 255 x scale + offset, each step rounded to float.
      const decode = (t) => Math.fround(Math.fround(Math.fround(t / 255) * g.scale) + g.offset);
      stored = decode(data[index]);
      next = data[index] === 255 ? Infinity : decode(data[index] + 1);
      if (value - stored > (g.scale / 255) * (1 + 1e-6) + 1e-6 * Math.abs(g.offset)) ++loose;
    } else if (bits === 16) {
      stored = half(u16[index]);
      const h = u16[index];  // the next half up: one bit step away from zero, or toward it below zero
      next = h === 0x8000 ? half(1) : h & 0x8000 ? half(h - 1) : half(h + 1);
    } else {
      stored = f32[index];
      next = value === stored ? Infinity : -Infinity;
    }
    if (!(stored <= value)) ++above;
    if (!(next > value)) ++loose;  // a larger stored value would still have been at or below it
  }
  expect(above === 0, `grid ${g.name}: ${above} of ${voxels} texels decode above their float value`);
  expect(loose === 0, `grid ${g.name}: ${loose} of ${voxels} texels lie more than one step below their float value`);
});

if (options.rewrite) writeFileSync(options.rewrite, ktx.write(container, { keepWriter: true }));

if (failures.length) {
  for (const failure of failures) console.error(`${file}: ${failure}`);
  process.exit(1);
}
console.log(`${file}: ${grids.length} grids of ${width} x ${height} x ${slices}, ${bits}-bit texels: every check holds`);
