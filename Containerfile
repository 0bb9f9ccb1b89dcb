# The `twin` image that jobs/k8s/*.yaml run (build, tag, push: jobs/CONTAINER.md).
#
#   podman build -t twin:latest -f Containerfile .      # or: docker build -t twin:latest -f Containerfile .
#   podman run --rm twin:latest plan scenes/suitcase.toml
#
# Layout: /usr/local/bin/twin; scenes/ and robots/ in /opt/twin, the WORKDIR, so the
# README's relative paths work (`twin run scenes/suitcase.toml` writes /opt/twin/out/suitcase;
# mount a volume on /opt/twin/out, or pass --out, to keep it). Runs as the non-root user
# `twin` (uid/gid 10001).
#
# The build step's cache mounts (crates.io downloads, target dir) need `podman build`
# (buildah) or `docker build` with BuildKit (Docker's default builder since 23.0). With
# Docker's legacy builder, drop them: sed '/^ *--mount=/d' Containerfile | docker build -t twin:latest -f - .

ARG RUST_VERSION=1.95

# ---- build: the release binary, by name (independent of which crate under sim/ holds it)
FROM docker.io/library/rust:${RUST_VERSION}-bookworm AS build
WORKDIR /src
# The whole workspace: every member's manifest must be present (the root one is the binary's,
# with tests/ as its integration tests), and robots/ and scenes/ are compiled in (include_str!).
COPY Cargo.toml Cargo.lock ./
COPY planner planner
COPY radar-model radar-model
COPY sim sim
COPY tests tests
COPY robots robots
COPY scenes scenes
# The binary is copied out of the cached target dir (a cache mount is not part of the image),
# its line tables stripped (299 MB -> 27 MB; the symbols stay, so backtraces name functions).
RUN \
    --mount=type=cache,id=twin-cargo-registry,target=/usr/local/cargo/registry,sharing=locked \
    --mount=type=cache,id=twin-target,target=/src/target,sharing=locked \
    cargo build --release --locked --bin twin \
    && install -D -m 0755 target/release/twin /out/twin \
    && strip --strip-debug /out/twin

# ---- runtime
FROM docker.io/library/debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates \
    && rm -rf /var/lib/apt/lists/*
RUN groupadd --gid 10001 twin \
    && useradd --uid 10001 --gid 10001 --create-home --shell /usr/sbin/nologin twin
COPY --from=build /out/twin /usr/local/bin/twin
WORKDIR /opt/twin
COPY scenes scenes
COPY robots robots
RUN mkdir out && chown twin:twin out
USER 10001:10001
ENTRYPOINT ["twin"]
CMD ["--help"]
