#!/usr/bin/env python3
"""Holds slow connections against a server on loopback for a fixed time, then stops by itself.

  slow_clients.py PORT SECONDS [HEADERS] [BODIES]

HEADERS connections send a request line, then one header byte every 2 s (slowloris); BODIES
connections announce a 50 MB upload and send 3 bytes every 2 s. Each comes from 127.0.0.2 and up
(5 per address); one the server closes is opened again. Prints how many the server closed.
"""
import socket
import sys
import threading
import time

port, seconds = int(sys.argv[1]), float(sys.argv[2])
headers = int(sys.argv[3]) if len(sys.argv) > 3 else 200
bodies = int(sys.argv[4]) if len(sys.argv) > 4 else 40
stop = threading.Event()
closed = [0]
lock = threading.Lock()


def run(kind, source):
    while not stop.is_set():
        s = socket.socket()
        try:
            s.settimeout(5)
            s.bind((source, 0))
            s.connect(("127.0.0.1", port))
            if kind == "header":
                s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
            else:
                s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
                          b"Content-Length: 52428800\r\n\r\n")
            while not stop.wait(2.0):
                s.sendall(b"X" if kind == "header" else b"v 0")
        except OSError:
            with lock:
                closed[0] += 1
        finally:
            s.close()
        stop.wait(0.2)


threads = []
for i in range(headers + bodies):
    kind = "header" if i < headers else "body"
    t = threading.Thread(target=run, args=(kind, "127.0.0.%d" % (2 + i // 5)), daemon=True)
    t.start()
    threads.append(t)
time.sleep(seconds)
stop.set()
for t in threads:
    t.join(10)
print("slow_clients: %d header + %d body connections for %.0f s; the server closed %d"
      % (headers, bodies, seconds, closed[0]))
