# Redocly CLI configuration for openapi.yaml (tools/README.md).
extends:
  - recommended
rules:
  # The project has not chosen a licence; stating one is its owner's call.
  info-license: off
  # The OPTIONS preflights answer 204 and nothing else (src/server/routes.c); every
  # other operation documents its 4XX responses.
  operation-4xx-response: off
