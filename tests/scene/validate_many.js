// node validate_many.js VALIDATOR_MODULE_DIR FILE...: the Khronos glTF-Validator on each FILE
// (self-contained .glb), one JSON line each: {file, errors, codes}. One node start for many files
// (tests/gltf/validate.js takes one).
const fs = require('fs');
const validator = require(process.argv[2]);
(async () => {
  for (const file of process.argv.slice(3)) {
    try {
      const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {maxIssues: 20});
      const codes = [...new Set(report.issues.messages.filter((m) => m.severity === 0).map((m) => m.code))];
      console.log(JSON.stringify({file, errors: report.issues.numErrors, codes}));
    } catch (e) {
      console.log(JSON.stringify({file, errors: -1, codes: [String(e)]}));
    }
  }
})();
