# The image scripts/k8s/render-job.yaml runs: the caustic binary on a
# slim Debian. Build it from the repository's root:
#   docker build -f scripts/k8s/Dockerfile -t caustic:latest .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --bin caustic

FROM debian:bookworm-slim
COPY --from=build /src/target/release/caustic /usr/local/bin/caustic
ENTRYPOINT ["caustic"]
