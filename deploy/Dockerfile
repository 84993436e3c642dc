# Two images from one build stage (podman/docker build --target server|sim):
#   server: muons-server and muons-client (its health check) with only the shared libraries
#           they load, copied from the build stage: no packages and their dependency closures.
#   sim:    muons-sim, muons-client and the campaign report: the packages holding the libraries
#           muons-sim links (ldd + dpkg -S in the build stage), and Python with pandas/scipy/matplotlib.
FROM docker.io/library/debian:bookworm-slim AS build
# The base image's own libraries: the server image has them already.
RUN ls /lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu > /base-libs.txt
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN MUONS_DEPS_FUZZ=0 bash /src/scripts/install-deps.sh
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DMUONS_BUILD_TESTS=OFF -DMUONS_BUILD_BENCH=OFF \
 && cmake --build /build -j"$(nproc)" --target muons-server muons-client muons-sim \
 && mkdir -p /out/bin /out/server-lib \
 && cp /build/server/muons-server /build/client/muons-client /build/sim/muons-sim /out/bin/ \
 && strip --strip-unneeded /out/bin/* \
 && ldd /out/bin/muons-server /out/bin/muons-client | awk '/=> \//{print $3}' | sort -u | while read -r lib; do \
      grep -qx "$(basename "$lib")" /base-libs.txt || cp -L "$lib" /out/server-lib/; \
    done \
 && strip --strip-unneeded /out/server-lib/* \
 && for b in /out/bin/muons-sim /out/bin/muons-client; do ldd "$b"; done | awk '/=> \//{print $3}' | sort -u | \
    while read -r lib; do \
      real=$(readlink -f "$lib"); \
      dpkg -S "$lib" "$real" "/usr${real#/usr}" "/usr${lib#/usr}" 2>/dev/null | head -1 | cut -d: -f1; \
    done | sort -u > /out/runtime-packages.txt \
 && test -s /out/runtime-packages.txt

FROM docker.io/library/debian:bookworm-slim AS server
COPY --from=build /out/server-lib/ /usr/local/lib/muons/
COPY --from=build /out/bin/muons-server /out/bin/muons-client /usr/local/bin/
# PROJ's database: a GeoTIFF upload's CRS (EPSG code -> units) is read with it (its grids and
# GDAL's data files are not needed for that: tested without them).
COPY --from=build /usr/share/proj/proj.db /usr/share/proj/proj.db
RUN echo /usr/local/lib/muons > /etc/ld.so.conf.d/muons.conf && ldconfig \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin muons \
 && mkdir -p /data && chown muons /data \
 && muons-server --help >/dev/null && muons-client --help >/dev/null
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

FROM docker.io/library/debian:bookworm-slim AS sim
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $(cat /tmp/runtime-packages.txt) \
    python3-pandas python3-scipy python3-matplotlib \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --home-dir /reports --shell /usr/sbin/nologin muons \
 && mkdir -p /reports && chown muons /reports
COPY --from=build /out/bin/muons-sim /out/bin/muons-client /usr/local/bin/
COPY sim/campaigns /usr/share/muons/campaigns
COPY sim/report/muons_report.py /usr/local/bin/muons-report
USER muons
WORKDIR /reports
ENTRYPOINT ["muons-sim"]
