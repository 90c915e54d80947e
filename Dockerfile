# syntax=docker/dockerfile:1

# Build stage: the release binary.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY benches ./benches
COPY examples ./examples
COPY web ./web
RUN cargo build --release --locked --bin motionsmith

# Runtime stage: the binary alone on a slim Debian, as an unprivileged user.
FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin motionsmith
COPY --from=build /src/target/release/motionsmith /usr/local/bin/motionsmith
USER 10001
ENV MOTIONSMITH_ADDR=0.0.0.0:8080 \
    MOTIONSMITH_LOG_FORMAT=json
EXPOSE 8080
# The binary probes itself: the image needs no curl.
HEALTHCHECK --interval=15s --timeout=5s --start-period=5s --retries=3 \
    CMD ["/usr/local/bin/motionsmith", "healthcheck"]
ENTRYPOINT ["/usr/local/bin/motionsmith"]
CMD ["serve"]
