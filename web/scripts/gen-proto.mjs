// Generates the TypeScript schema (src/gen/) from proto/ with protoc and protoc-gen-es.
// The wire schema has one source, proto/; the generated code is never committed.
import { execFileSync } from "node:child_process";
import { mkdirSync, rmSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const web = join(dirname(fileURLToPath(import.meta.url)), "..");
const protoRoot = join(web, "..", "proto");
const out = join(web, "src", "gen");
const files = ["myolive/v1/live.proto", "myolive/v1/model.proto", "myolive/v1/server.proto"];

rmSync(out, { recursive: true, force: true });
mkdirSync(out, { recursive: true });
const plugin = join(web, "node_modules", ".bin", "protoc-gen-es");
try {
  execFileSync(
    "protoc",
    [`--plugin=protoc-gen-es=${plugin}`, `-I${protoRoot}`, `--es_out=${out}`,
     "--es_opt=target=ts,import_extension=js", ...files],
    { stdio: "inherit" },
  );
} catch (e) {
  const why = e.code === "ENOENT" ? "protoc not found (Debian package protobuf-compiler)" : e.message;
  console.error(`gen-proto: ${why}`);
  process.exit(1);
}
console.log(`gen-proto: ${files.join(", ")} -> src/gen`);
