# colonflat with a PACS: the rendering service and an Orthanc with the DICOMweb plugin, wired by
# service name on the compose network. Every port is published on the host's loopback only.
#   COLONFLAT_READ_TOKENS=r1 COLONFLAT_WRITE_TOKENS=w1 docker compose -f docker/compose.yaml up -d
# Tokens are required: from the container's point of view no client is loopback, and a server
# without tokens answers loopback clients only.
name: colonflat

services:
  colonflat:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: colonflat:latest
    command:
      - serve
      - --data
      - /var/lib/colonflat/data
      - --host
      - 0.0.0.0
      - --port
      - "8080"
      - --dicomweb
      - pacs=http://orthanc:8042/dicom-web/
    environment:
      COLONFLAT_READ_TOKENS: ${COLONFLAT_READ_TOKENS:?set COLONFLAT_READ_TOKENS (comma-separated)}
      COLONFLAT_WRITE_TOKENS: ${COLONFLAT_WRITE_TOKENS:?set COLONFLAT_WRITE_TOKENS (comma-separated)}
    volumes:
      - colonflat-data:/var/lib/colonflat/data
    ports:
      - "127.0.0.1:8080:8080"
    depends_on:
      - orthanc
    restart: unless-stopped

  orthanc:
    image: orthancteam/orthanc:24.12.1
    environment:
      ORTHANC__NAME: colonflat-pacs
      DICOM_WEB_PLUGIN_ENABLED: "true"
      ORTHANC__DICOM_WEB__ENABLE: "true"
      ORTHANC__DICOM_WEB__ROOT: /dicom-web/
      # Reachable only from the compose network and the host's loopback (below); put a proxy
      # with authentication in front before publishing it further.
      ORTHANC__AUTHENTICATION_ENABLED: "false"
    volumes:
      - orthanc-db:/var/lib/orthanc/db
    ports:
      - "127.0.0.1:8042:8042"  # REST, web UI and DICOMweb
      - "127.0.0.1:4242:4242"  # DICOM (C-STORE from a scanner or workstation)
    restart: unless-stopped

volumes:
  colonflat-data:
  orthanc-db:
