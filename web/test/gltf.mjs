// The Khronos glTF validator (gltf-validator from the npm registry) on exported .glb files:
//
//   node test/gltf.mjs FILE.glb ...
//
// Prints the validator's counts and every error; exits 1 when a file has an error (warnings
// and infos are printed, not counted as failures). Closes with "N passed, N failed".
import validator from "gltf-validator";
import { readFileSync } from "node:fs";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node test/gltf.mjs FILE.glb ...");
  process.exit(2);
}
let passed = 0, failed = 0;
for (const f of files) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(f)), { uri: f, maxIssues: 100 });
  const i = report.issues;
  const info = report.info || {};
  console.log(`${f}: validator ${report.validatorVersion}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints; ${info.totalVertexCount ?? "?"} vertices, ${info.animationCount ?? "?"} animations`);
  for (const m of i.messages) {
    if (m.severity <= 1) console.log(`  ${m.severity === 0 ? "error" : "warning"} ${m.code} at ${m.pointer ?? ""}: ${m.message}`);
  }
  const ok = i.numErrors === 0 && info.animationCount > 0;
  if (ok) passed++; else failed++;
  console.log(`${ok ? "ok  " : "FAIL"} ${f}: no errors${info.animationCount > 0 ? "" : " (but no animation)"}`);
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
