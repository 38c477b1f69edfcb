#!/usr/bin/env node
// The Khronos glTF validator (npm gltf-validator, installed under tools/ by
// tools/bootstrap.sh or `npm ci --prefix tools`) on each file given; prints
// one JSON object: file -> {numErrors, numWarnings, numInfos, numHints,
// messages: [{code, severity, message, pointer}]}. Exit 0 unless a file
// cannot be read or parsed at all.
const fs = require("fs");
const path = require("path");
const validator = require(path.join(__dirname, "node_modules", "gltf-validator"));

async function main(files) {
  const out = {};
  for (const file of files) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)),
                                                 { uri: path.basename(file), maxIssues: 100 });
    const issues = report.issues;
    out[file] = {
      numErrors: issues.numErrors, numWarnings: issues.numWarnings,
      numInfos: issues.numInfos, numHints: issues.numHints,
      messages: issues.messages.map((m) => ({ code: m.code, severity: m.severity,
                                               message: m.message, pointer: m.pointer })),
      info: report.info,
    };
  }
  process.stdout.write(JSON.stringify(out, null, 1) + "\n");
}

main(process.argv.slice(2)).catch((e) => { process.stderr.write(String(e) + "\n"); process.exit(1); });
