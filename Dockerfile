# Serves the dashboard with the README's own quick-start command (`make serve`), here
# explicitly to the network: inside a container the loopback default would be unreachable.
# ORIGIN is the host[:port] the browser uses (comma-separated list), e.g.
#   docker run -p 8080:5006 -e ORIGIN=localhost:8080 wetgran
FROM python:3.11-slim-bookworm
RUN apt-get update -qq && apt-get install -y -qq make && rm -rf /var/lib/apt/lists/*
WORKDIR /srv/wetgran
COPY . .
RUN make setup
EXPOSE 5006
ENV ORIGIN=localhost:5006
CMD ["sh", "-c", "make serve ADDRESS=0.0.0.0 ORIGIN=\"$ORIGIN\""]
