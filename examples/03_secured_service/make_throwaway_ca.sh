#!/bin/sh
# A throw-away certificate authority and a service certificate signed by it, for trying TLS
# with twinarm (docs/security.md). Not for production: the CA's key lies beside its
# certificate, and both expire after DAYS days.
#
#   sh examples/03_secured_service/make_throwaway_ca.sh [FOLDER] [HOST]
#
# writes into FOLDER (default ./tls): ca.pem and ca.key (the CA), service.pem and service.key
# (the service's certificate, for DNS name "localhost", IP 127.0.0.1 and HOST if given).
set -eu
folder=${1:-tls}
host=${2:-}
days=${DAYS:-7}
mkdir -p "$folder"
cd "$folder"
umask 077
names="DNS:localhost,IP:127.0.0.1"
if [ -n "$host" ]; then
    case "$host" in
        *[!0-9.]*) names="$names,DNS:$host" ;;
        *) names="$names,IP:$host" ;;
    esac
fi
openssl req -x509 -newkey rsa:2048 -nodes -sha256 -days "$days" -subj "/CN=twinarm throw-away CA" \
    -keyout ca.key -out ca.pem 2>/dev/null
openssl req -newkey rsa:2048 -nodes -sha256 -subj "/CN=twinarm service" \
    -keyout service.key -out service.csr 2>/dev/null
printf 'subjectAltName=%s\nbasicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth,clientAuth\n' \
    "$names" > service.ext
openssl x509 -req -sha256 -days "$days" -in service.csr -CA ca.pem -CAkey ca.key \
    -CAcreateserial -extfile service.ext -out service.pem 2>/dev/null
rm -f service.csr service.ext ca.srl
echo "wrote $folder/ca.pem, $folder/ca.key, $folder/service.pem, $folder/service.key ($names)"
