# colonflat: multi-stage build on Debian 12. Both stages install packages through the project's
# one install script, so the package lists cannot drift from what CI tests.
#   docker build -f docker/Dockerfile -t colonflat .
FROM debian:12 AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
COPY web/package.json web/package-lock.json web/
RUN ./scripts/install-deps.sh
COPY CMakeLists.txt ./
COPY core core
COPY server server
COPY shaders shaders
COPY tests tests
COPY bench bench
COPY web web
COPY scripts scripts
RUN ./scripts/build.sh release

FROM debian:12 AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
RUN useradd --system --create-home --home-dir /var/lib/colonflat colonflat
COPY --from=build /src/build/colonflat /usr/local/bin/colonflat
COPY --from=build /src/shaders /usr/local/share/colonflat/shaders
COPY --from=build /src/web /usr/local/share/colonflat/web
# The renderer reads its GLSL at run time; without this it would fall back to the CPU.
ENV COLONFLAT_SHADER_DIR=/usr/local/share/colonflat/shaders
USER colonflat
VOLUME ["/var/lib/colonflat/data"]
WORKDIR /var/lib/colonflat
ENTRYPOINT ["/usr/local/bin/colonflat"]
CMD ["phantom", "--out", "/var/lib/colonflat/data/phantom"]
