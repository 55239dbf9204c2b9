// Prints the JSON Schema that @foxglove/schemas publishes for one message name (e.g. SceneUpdate).
import * as schemas from "@foxglove/schemas/jsonschema.js";

const name = process.argv[2];
if (!(name in schemas)) {
  console.error(`@foxglove/schemas has no JSON Schema called ${name}`);
  process.exit(2);
}
process.stdout.write(JSON.stringify(schemas[name]));
