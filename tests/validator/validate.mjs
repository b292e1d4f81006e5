// Validate glTF/GLB files with the Khronos glTF validator; prints one JSON report per line:
// {"file", "errors", "warnings", "infos", "hints", "messages": [{code, message, severity, pointer}]}
// External resources (.bin, .png beside a .gltf) are read relative to the file.
import { readFile } from "node:fs/promises";
import path from "node:path";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");

for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(await readFile(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 100,
    externalResourceFunction: (uri) =>
      readFile(path.join(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
  const i = report.issues;
  console.log(JSON.stringify({
    file,
    errors: i.numErrors,
    warnings: i.numWarnings,
    infos: i.numInfos,
    hints: i.numHints,
    messages: i.messages.map((m) => ({ code: m.code, message: m.message, severity: m.severity, pointer: m.pointer })),
  }));
}
