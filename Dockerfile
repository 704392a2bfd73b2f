# Serves the dashboard with the README's own quick-start command (`make serve`).
FROM python:3.11-slim-bookworm
RUN apt-get update -qq && apt-get install -y -qq make && rm -rf /var/lib/apt/lists/*
WORKDIR /srv/wetgran
COPY . .
RUN make setup
EXPOSE 5006
CMD ["make", "serve"]
