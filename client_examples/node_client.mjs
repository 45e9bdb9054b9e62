#!/usr/bin/env node
// Unfold service client for Node 18+ (global fetch, FormData, Blob; no packages).
//
//   node client_examples/node_client.mjs MESH OUTPUT [OPTIONS_JSON]
//
// Submits MESH, polls the job until it is final, writes the result to OUTPUT and prints the
// stats JSON. UNFOLD_URL (default http://127.0.0.1:8080) and UNFOLD_TOKEN configure it.
// Example, from the repository root:
//   node client_examples/node_client.mjs tests/data/gltf/Box/glTF-Binary/Box.glb box_uv.glb
import { readFile, writeFile } from "node:fs/promises";
import { basename } from "node:path";

const [mesh, output, options = "{}"] = process.argv.slice(2);
if (!mesh || !output) {
  console.error("usage: node_client.mjs MESH OUTPUT [OPTIONS_JSON]");
  process.exit(2);
}
const url = (process.env.UNFOLD_URL ?? "http://127.0.0.1:8080").replace(/\/$/, "");
const headers = process.env.UNFOLD_TOKEN ? { Authorization: `Bearer ${process.env.UNFOLD_TOKEN}` } : {};

async function call(path, init = {}) {
  const res = await fetch(url + path, { ...init, headers: { ...headers, ...(init.headers ?? {}) } });
  if (!res.ok) throw new Error(`${init.method ?? "GET"} ${path}: ${res.status} ${await res.text()}`);
  return res;
}

try {
  const form = new FormData();
  form.append("mesh", new Blob([await readFile(mesh)]), basename(mesh));
  form.append("options", new Blob([options], { type: "application/json" }));
  let job = await (await call("/v1/jobs", { method: "POST", body: form })).json();
  console.error(`node_client: job ${job.id} ${job.status}`);
  while (!["succeeded", "failed", "canceled"].includes(job.status)) {
    await new Promise((r) => setTimeout(r, 200));
    job = await (await call(`/v1/jobs/${job.id}`)).json();
  }
  if (job.status !== "succeeded") {
    console.error(`node_client: job ${job.status}: ${JSON.stringify(job.error)}`);
    process.exit(1);
  }
  const result = Buffer.from(await (await call(`/v1/jobs/${job.id}/result`)).arrayBuffer());
  await writeFile(output, result);
  console.log(JSON.stringify(job.stats, null, 2));
} catch (err) {
  console.error(`node_client: ${err.message}`);
  process.exit(1);
}
