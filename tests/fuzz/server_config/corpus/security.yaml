tls-cert: a.pem
tls-key: a.key
tls-client-ca: ca.pem
inference-token-file: t
admin-token-file: u
reflection: false
