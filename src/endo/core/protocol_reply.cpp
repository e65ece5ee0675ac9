// The protocol's reply writer: every answer is put together here, with the checksum and the
// sequence number of the line it answers (protocol.h, docs/protocol.md "Answers").
#include "decimal_text.h"
#include "protocol.h"
#include "protocol_texts.h"

namespace endo {

using namespace text;

namespace {
char hexDigit(uint8_t nibble) {
  return static_cast<char>(nibble < 10 ? '0' + nibble : 'A' - 10 + nibble);
}
}  // namespace

void Protocol::put(const char* text, uint8_t length) {
  reply_checksum_ = static_cast<uint8_t>(reply_checksum_ ^ lineChecksum(text, length));
  out_.write(text, length);
}

void Protocol::putChar(char c) { put(&c, 1); }

void Protocol::putP(const char* text_P) {
  char chunk[16];
  uint8_t n = 0;
  for (;;) {
    const char c = readProgmemChar(text_P++);
    if (c == '\0') break;
    chunk[n++] = c;
    if (n == sizeof chunk) {
      put(chunk, n);
      n = 0;
    }
  }
  if (n) put(chunk, n);
}

void Protocol::putUint(uint32_t value) {
  char buf[11];
  put(buf, formatUint(value, buf));
}

void Protocol::putDecimal(int32_t value, uint8_t decimals) {
  char buf[16];
  put(buf, formatDecimal(value, decimals, buf));
}

void Protocol::putKeyUint(const char* key_P, uint32_t value) {
  putP(key_P);
  putUint(value);
}

void Protocol::putKeyDecimal(const char* key_P, int32_t value, uint8_t decimals) {
  putP(key_P);
  putDecimal(value, decimals);
}

void Protocol::putDir(int8_t direction) {
  putP(kDir);
  if (direction < 0) putChar('-');
  putChar('1');
}

void Protocol::beginReply(bool ok) {
  reply_checksum_ = 0;
  putP(ok ? kOk : kError);
  if (reply_has_sequence_) {  // "ok #5 ..." and "error: #5 ..."
    if (ok) putChar(' ');
    putChar('#');
    putUint(reply_sequence_);
    if (!ok) putChar(' ');
  }
}

void Protocol::beginOkSpace() {
  beginReply(true);
  putChar(' ');
}

void Protocol::endReply() {
  char tail[5];
  char* p = tail;
  // Answers to a checksummed line carry a checksum too, computed the same way.
  if (reply_has_checksum_) {
    const uint8_t x = reply_checksum_;
    *p++ = '*';
    *p++ = hexDigit(static_cast<uint8_t>(x >> 4));
    *p++ = hexDigit(static_cast<uint8_t>(x & 15));
  }
  *p++ = '\r';
  *p++ = '\n';
  out_.write(tail, static_cast<uint8_t>(p - tail));
}

void Protocol::okEnd() {
  beginReply(true);
  endReply();
}

void Protocol::fail(const char* reason_P, uint8_t field) {
  beginReply(false);
  putP(reason_P);
  if (field) {
    putKeyUint(kField, field);
    putChar(')');
  }
  endReply();
}

void Protocol::failStatus(Status status, uint8_t field) { fail(statusText_P(status), field); }

void Protocol::failParse(ParseError error, uint8_t field) { fail(parseErrorText_P(error), field); }

void Protocol::failRange(uint8_t field) { failStatus(Status::kOutOfRange, field); }

void Protocol::putResult(Status status) {
  if (status != Status::kOk) {
    failStatus(status);
  } else {
    okEnd();
  }
}

void Protocol::putMove(Status status, uint8_t range_field) {
  if (status != Status::kOk) {
    failStatus(status, status == Status::kOutOfRange ? range_field : 0);
    return;
  }
  beginReply(true);
  putKeyUint(kMove, controller_.moveDuration());
  putP(kMs);
  const uint8_t clamped = controller_.lastClamped();
  if (clamped) putKeyUint(kClamped, clamped);
  endReply();
}

}  // namespace endo
