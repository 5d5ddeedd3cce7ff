# The image of examples/pipelines/k8s-indexed-job.yaml: Debian 12 with lavapipe (Vulkan on the
# CPU; on GPU nodes, add the vendor's Vulkan driver) and halfway's release binary on the PATH.
# Build it from the repository's root:
#   docker build -f examples/pipelines/Dockerfile -t REGISTRY/halfway:0.1.0 .
#   docker push REGISTRY/halfway:0.1.0

# The build: Debian 12 with a Rust toolchain, as README's first command assumes.
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin halfway

# The runtime: README's first command's install step (lavapipe), without the build tools.
FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends mesa-vulkan-drivers \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/halfway /usr/local/bin/halfway
WORKDIR /data
CMD ["halfway", "--help"]
