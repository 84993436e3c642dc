# muons-server (and muons-client, muons-sim) as a container image.
# Build stage: the project's own dependency script, then the binaries. Runtime stage: only
# the shared libraries the binaries link (found with ldd and dpkg in the build stage).
FROM docker.io/library/debian:bookworm-slim AS build
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN MUONS_DEPS_FUZZ=0 bash /src/scripts/install-deps.sh
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DMUONS_BUILD_TESTS=OFF -DMUONS_BUILD_BENCH=OFF \
 && cmake --build /build -j"$(nproc)" --target muons-server muons-client muons-sim \
 && mkdir -p /out/bin \
 && cp /build/server/muons-server /build/client/muons-client /build/sim/muons-sim /out/bin/ \
 && for b in /out/bin/*; do ldd "$b"; done | awk '/=> \//{print $3}' | sort -u | while read -r lib; do \
      real=$(readlink -f "$lib"); \
      dpkg -S "$lib" "$real" "/usr${real#/usr}" "/usr${lib#/usr}" 2>/dev/null | head -1 | cut -d: -f1; \
    done | sort -u > /out/runtime-packages.txt \
 && test -s /out/runtime-packages.txt

FROM docker.io/library/debian:bookworm-slim
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
# python3 with pandas/scipy/matplotlib runs the campaign report (the compose file's sim job).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $(cat /tmp/runtime-packages.txt) \
    python3-pandas python3-scipy python3-matplotlib \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin muons \
 && mkdir -p /data /reports && chown muons /data /reports
COPY --from=build /out/bin/ /usr/local/bin/
COPY sim/campaigns /usr/share/muons/campaigns
COPY sim/report/muons_report.py /usr/local/bin/muons-report
USER muons
VOLUME /data
EXPOSE 50051 9464
# Every flag is also an environment variable (MUONS_<FLAG>); these make the container listen
# on all interfaces and keep maps on the volume.
ENV MUONS_LISTEN=0.0.0.0:50051 MUONS_METRICS_LISTEN=0.0.0.0:9464 MUONS_DATA_DIR=/data MUONS_LOG_FORMAT=json
# The gRPC health service, on the port MUONS_LISTEN names.
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s --retries=3 \
  CMD ["/bin/sh", "-c", "exec muons-client --server 127.0.0.1:${MUONS_LISTEN##*:} --timeout 2 health"]
ENTRYPOINT ["muons-server"]
