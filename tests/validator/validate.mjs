// Validate glTF/GLB files with the Khronos glTF-Validator and print one JSON line per file:
// {"file", "errors", "warnings", "codes": {CODE: {"severity", "count"}}, "messages": [...]}.
// Usage: node validate.mjs FILE...
import fs from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const SEVERITY = ['error', 'warning', 'info', 'hint'];

for (const file of process.argv.slice(2)) {
  const dir = path.dirname(file);
  const bytes = new Uint8Array(await fs.readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: async (uri) =>
      new Uint8Array(await fs.readFile(path.resolve(dir, decodeURIComponent(uri)))),
  });
  const codes = {};
  const messages = [];
  for (const m of report.issues.messages) {
    const entry = (codes[m.code] ??= { severity: SEVERITY[m.severity], count: 0 });
    entry.count += 1;
    if (m.severity <= 1 && messages.length < 20) messages.push(`${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  console.log(JSON.stringify({
    file,
    errors: report.issues.numErrors,
    warnings: report.issues.numWarnings,
    codes,
    messages,
  }));
}
