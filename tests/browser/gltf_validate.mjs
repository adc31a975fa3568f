// The Khronos glTF validator (npm gltf-validator) on one .glb or .gltf, its external files read
// beside it: node gltf_validate.mjs VALIDATOR_DIR FILE -> the report's issues as JSON on stdout.
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";

const [validatorDir, file] = process.argv.slice(2);
const validator = createRequire(import.meta.url)(validatorDir);
const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
  uri: path.basename(file),
  maxIssues: 0,
  externalResourceFunction: async (uri) =>
    new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri)))),
});
process.stdout.write(JSON.stringify(report.issues));
