#!/usr/bin/env python3
"""Unfold service client on the Python standard library only.

    python_client.py MESH OUTPUT [--options JSON] [--url URL] [--token TOKEN]

Submits MESH (multipart parts `mesh` and `options`), polls the job until it is final,
writes the result to OUTPUT and prints the stats JSON. Exit status 1 when the job fails.
UNFOLD_URL / UNFOLD_TOKEN are the defaults of --url / --token. Example, from the
repository root:

    python3 client_examples/python_client.py tests/data/disk/cat_head.obj cat_head_uv.obj
"""
import argparse
import json
import os
import sys
import time
import urllib.error
import urllib.request
import uuid


def multipart(fields):
    """fields: [(name, filename or None, content_type, bytes)] -> (body, content_type)."""
    boundary = uuid.uuid4().hex
    out = bytearray()
    for name, filename, ctype, data in fields:
        out += f"--{boundary}\r\n".encode()
        disposition = f'form-data; name="{name}"'
        if filename:
            disposition += f'; filename="{os.path.basename(filename)}"'
        out += f"Content-Disposition: {disposition}\r\nContent-Type: {ctype}\r\n\r\n".encode()
        out += data + b"\r\n"
    out += f"--{boundary}--\r\n".encode()
    return bytes(out), f"multipart/form-data; boundary={boundary}"


class Client:
    def __init__(self, url, token=None):
        self.url = url.rstrip("/")
        self.headers = {"Authorization": f"Bearer {token}"} if token else {}

    def request(self, method, path, body=None, content_type=None):
        headers = dict(self.headers)
        if content_type:
            headers["Content-Type"] = content_type
        req = urllib.request.Request(self.url + path, data=body, method=method, headers=headers)
        try:
            with urllib.request.urlopen(req, timeout=60) as resp:
                return resp.status, resp.read()
        except urllib.error.HTTPError as err:  # 4xx / 5xx: a problem document
            problem = err.read().decode("utf-8", "replace")
            raise RuntimeError(f"{method} {path}: {err.code} {problem}") from None

    def submit(self, mesh_path, options):
        with open(mesh_path, "rb") as f:
            mesh = f.read()
        body, ctype = multipart([
            ("mesh", mesh_path, "application/octet-stream", mesh),
            ("options", None, "application/json", json.dumps(options).encode()),
        ])
        _, data = self.request("POST", "/v1/jobs", body, ctype)
        return json.loads(data)

    def wait(self, job_id, poll_s=0.2):
        while True:
            _, data = self.request("GET", f"/v1/jobs/{job_id}")
            job = json.loads(data)
            if job["status"] in ("succeeded", "failed", "canceled"):
                return job
            time.sleep(poll_s)

    def result(self, job_id):
        return self.request("GET", f"/v1/jobs/{job_id}/result")[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh")
    parser.add_argument("output")
    parser.add_argument("--options", default="{}", help="options JSON (see proto/schemas/options.schema.json)")
    parser.add_argument("--url", default=os.environ.get("UNFOLD_URL", "http://127.0.0.1:8080"))
    parser.add_argument("--token", default=os.environ.get("UNFOLD_TOKEN"))
    args = parser.parse_args()

    client = Client(args.url, args.token)
    try:
        job = client.submit(args.mesh, json.loads(args.options))
        print(f"python_client: job {job['id']} {job['status']}", file=sys.stderr)
        job = client.wait(job["id"])
        if job["status"] != "succeeded":
            print(f"python_client: job {job['status']}: {json.dumps(job['error'])}", file=sys.stderr)
            return 1
        with open(args.output, "wb") as f:
            f.write(client.result(job["id"]))
    except RuntimeError as err:
        print(f"python_client: {err}", file=sys.stderr)
        return 1
    print(json.dumps(job["stats"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
