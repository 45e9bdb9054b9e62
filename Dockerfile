# syntax=docker/dockerfile:1
# Unfold service image: build with the same install script and CMake commands as the README
# (docs/deployment.md, "Containers") and CI, run unfold-server as a numeric non-root user on 0.0.0.0:8080.
#   docker build -t unfold . && docker run --rm -p 8080:8080 unfold

FROM debian:bookworm-slim AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
# nodejs and npm for this stage only: three.js (server/web/package-lock.json), which the build
# embeds in unfold-server for the page at / (docs/web.md). The runtime stage has no node.
RUN scripts/install-deps.sh \
 && apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nodejs npm \
 && rm -rf /var/lib/apt/lists/*
COPY . .
RUN npm ci --prefix server/web --no-audit --no-fund
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DUNFOLD_BUILD_TESTS=OFF \
 && cmake --build build -j2 --target unfold-server unfold unfold-decode

FROM debian:bookworm-slim AS runtime
# Runtime libraries only: SuiteSparse (CHOLMOD), OpenMesh, cpp-httplib, Draco and meshoptimizer
# (glTF), assimp (for unfold-decode only) and what they pull in; openblas-pthread, which unfold-server links for its pool of
# concurrent solver threads (server/src/blas_threads.h).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libcholmod3 libopenmesh1 libopenblas0-pthread libcpp-httplib0.11 libdraco7 libmeshoptimizer2d \
      libpng16-16 libjpeg62-turbo \
      libhiredis0.14 \
      libassimp5 \
      curl ca-certificates \
 && rm -rf /var/lib/apt/lists/*
# unfold-decode beside unfold-server: the sandboxed assimp decoder child (docs/formats.md).
COPY --from=build /src/build/bin/unfold-server /src/build/bin/unfold /src/build/bin/unfold-decode /usr/local/bin/
USER 10001:10001
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s --retries=3 \
  CMD ["curl", "-fsS", "http://127.0.0.1:8080/healthz"]
ENTRYPOINT ["/usr/local/bin/unfold-server", "--bind", "0.0.0.0", "--port", "8080"]
