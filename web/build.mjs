// Bundles the report's JavaScript libraries from node_modules (installed by `npm ci` from
// package-lock.json) into dist/: vendor.js (uPlot + the parts of three.js the 3D player uses,
// minified), vendor.css (uPlot's stylesheet) and LICENSES.txt (the licence text of every
// package in the bundle, which the report embeds beside the code). crates/tankdyn-report's
// build.rs embeds these three files in the binary when they exist (docs/report.md).
import { build } from "esbuild";
import { readFileSync, writeFileSync, mkdirSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));

// LICENSES.md lists every package of package-lock.json with its version and licence.
{
  const lock = JSON.parse(readFileSync(join(here, "package-lock.json"), "utf8"));
  const listed = readFileSync(join(here, "LICENSES.md"), "utf8");
  const rows = [...listed.matchAll(/^\| ([^|]+?) \| ([^|]+?) \| ([^|]+?) \|$/gm)].map((m) => m.slice(1));
  const problems = [];
  for (const [key, p] of Object.entries(lock.packages)) {
    if (!key) continue;
    const name = key.replace(/^.*node_modules\//, "");
    const esbuildPlatform = name.startsWith("@esbuild/");
    const row = rows.find((r) => r[0] === name || (esbuildPlatform && r[0].startsWith("@esbuild/linux-x64")));
    if (!row) problems.push(`${name} ${p.version} is not in LICENSES.md`);
    else if (row[1] !== p.version || row[2] !== p.license) problems.push(`${name}: LICENSES.md says ${row[1]} ${row[2]}, package-lock.json ${p.version} ${p.license}`);
  }
  if (problems.length) {
    console.error("web/LICENSES.md disagrees with package-lock.json:\n  " + problems.join("\n  "));
    process.exit(1);
  }
}
const dist = join(here, "dist");
mkdirSync(dist, { recursive: true });

const result = await build({
  entryPoints: [join(here, "src/vendor.js")],
  bundle: true,
  minify: true,
  format: "iife",
  target: "es2020",
  legalComments: "none",
  metafile: true,
  outfile: join(dist, "vendor.js"),
  logLevel: "warning",
});

// Every package that contributed code to the bundle, with its version and licence text.
const packages = new Set();
for (const input of Object.keys(result.metafile.inputs)) {
  const m = input.match(/node_modules\/((?:@[^/]+\/)?[^/]+)\//);
  if (m) packages.add(m[1]);
}
let licences = "";
for (const name of [...packages].sort()) {
  const dir = join(here, "node_modules", name);
  const pkg = JSON.parse(readFileSync(join(dir, "package.json"), "utf8"));
  const text = readFileSync(join(dir, "LICENSE"), "utf8").trim();
  licences += `${name} ${pkg.version} (${pkg.license})\n\n${text}\n\n`;
}
writeFileSync(join(dist, "LICENSES.txt"), licences);
writeFileSync(
  join(dist, "vendor.css"),
  readFileSync(join(here, "node_modules/uplot/dist/uPlot.min.css"), "utf8"),
);
const size = readFileSync(join(dist, "vendor.js")).length;
console.log(`web/dist/vendor.js: ${(size / 1024).toFixed(0)} KiB from ${[...packages].sort().join(", ")}`);
