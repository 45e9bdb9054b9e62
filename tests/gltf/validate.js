// node validate.js VALIDATOR_MODULE_DIR FILE: runs the Khronos glTF-Validator on FILE (external
// resources read relative to it) and prints the report's issues summary as one JSON line.
const fs = require('fs');
const path = require('path');
const validator = require(process.argv[2]);
const file = process.argv[3];
validator
  .validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 100,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        try {
          resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri)))));
        } catch (e) {
          reject(e.toString());
        }
      }),
  })
  .then((report) => {
    const messages = report.issues.messages
      .filter((m) => m.severity <= 1)
      .map((m) => ({code: m.code, severity: m.severity, pointer: m.pointer, message: m.message}));
    console.log(JSON.stringify({
      errors: report.issues.numErrors,
      warnings: report.issues.numWarnings,
      infos: report.issues.numInfos,
      messages: messages,
    }));
  })
  .catch((e) => {
    console.log(JSON.stringify({errors: -1, exception: String(e)}));
    process.exit(2);
  });
