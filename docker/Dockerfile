# colonflat: multi-stage build on Debian 12. Both stages install packages through the project's
# one install script (scripts/install-deps.sh; --runtime for the second stage), so the package
# lists cannot drift from what CI tests and this file holds none of its own.
#   docker build -f docker/Dockerfile -t colonflat .
#   docker run -p 127.0.0.1:8080:8080 -e COLONFLAT_READ_TOKENS=… -e COLONFLAT_WRITE_TOKENS=… colonflat
# With no token configured the service only answers loopback clients, which from outside the
# container is nobody: pass the comma-separated token lists (read; write also uploads).
FROM debian:12 AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
COPY web/package.json web/package-lock.json web/
RUN ./scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY CMakeLists.txt ./
COPY core core
COPY server server
COPY shaders shaders
COPY tests tests
COPY bench bench
COPY web web
COPY scripts scripts
# Only the executable and the assembled viewer: the tests and benchmarks run in CI, not here.
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOLONFLAT_BENCH=OFF \
 && cmake --build build --target colonflat colonflat_web

FROM debian:12 AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
# A fixed uid, so that a bind-mounted data directory can be given to it on the host.
RUN useradd --system --uid 10001 --create-home --home-dir /var/lib/colonflat colonflat \
 && mkdir -p /var/lib/colonflat/data && chown colonflat:colonflat /var/lib/colonflat/data
COPY --from=build /src/build/colonflat /usr/local/bin/colonflat
COPY --from=build /src/shaders /usr/local/share/colonflat/shaders
COPY --from=build /src/build/web /usr/local/share/colonflat/web
# The renderer reads its GLSL at run time (without it, it would fall back to the CPU), and the
# server serves the viewer from here.
ENV COLONFLAT_SHADER_DIR=/usr/local/share/colonflat/shaders \
    COLONFLAT_WEB_DIR=/usr/local/share/colonflat/web
USER colonflat
# Declared after the chown: a new named volume starts with the colonflat user's ownership.
VOLUME ["/var/lib/colonflat/data"]
WORKDIR /var/lib/colonflat
EXPOSE 8080
# /healthz needs no token; curl comes from install-deps.sh's runtime list.
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
  CMD ["curl", "--fail", "--silent", "--show-error", "--max-time", "4", "http://127.0.0.1:8080/healthz"]
ENTRYPOINT ["/usr/local/bin/colonflat"]
CMD ["serve", "--data", "/var/lib/colonflat/data", "--host", "0.0.0.0", "--port", "8080"]
