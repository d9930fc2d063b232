// Validates glTF files with the Khronos glTF Validator (the npm package `gltf-validator`):
// node validate-gltf.cjs FILE... — prints each file's error, warning and info counts and
// every error, and exits with 1 if any file has an error.
const fs = require("fs");
const path = require("path");
const validator = require("gltf-validator");

async function validate(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURI(uri))))),
  });
  const issues = report.issues;
  console.log(
    `${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ${issues.numInfos} infos`,
  );
  // Severity 0 is an error, 1 a warning.
  for (const message of issues.messages.filter((m) => m.severity <= 1)) {
    const kind = message.severity === 0 ? "error" : "warning";
    console.log(`  ${kind} ${message.code} at ${message.pointer}: ${message.message}`);
  }
  return issues.numErrors;
}

(async () => {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error("usage: node validate-gltf.cjs FILE...");
    process.exit(2);
  }
  let errors = 0;
  for (const file of files) {
    try {
      errors += await validate(file);
    } catch (reason) {
      console.log(`${file}: not glTF: ${reason}`);
      errors += 1;
    }
  }
  process.exit(errors > 0 ? 1 : 0);
})();
